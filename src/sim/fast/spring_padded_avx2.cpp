// spring_padded_avx2.cpp — the AVX2 copy of the padded spring product
// (sim/fast/spring_padded_product.h): one 256-bit register per particle, lane by lane the
// operations of the plain C++ copy in the same order, so the same bits.
#include "sim/fast/spring_padded_product.h"

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>

namespace partsim::fast {

__attribute__((target("avx2"))) void detail::scatterSpringsPaddedAvx2(
    const SpringLinearisation* lin, std::size_t count, const double* __restrict p,
    double* __restrict out) {
  for (std::size_t k = 0; k < count; ++k) {
    const SpringLinearisation& L = lin[k];
    double* oa = &out[4 * std::size_t{L.a}];
    double* ob = &out[4 * std::size_t{L.b}];
    const __m256d d = _mm256_sub_pd(_mm256_loadu_pd(&p[4 * std::size_t{L.a}]),
                                    _mm256_loadu_pd(&p[4 * std::size_t{L.b}]));
    const __m256d w = _mm256_loadu_pd(reinterpret_cast<const double*>(&L));  // u, α
    const __m256d v = _mm256_mul_pd(w, d);
    const __m256d t = _mm256_add_pd(v, _mm256_permute2f128_pd(v, v, 1));  // v0+v2, v1+v3, ..
    const __m256d sum = _mm256_add_pd(t, _mm256_permute_pd(t, 5));        // (v0+v2)+(v1+v3)
    const __m256d sv = _mm256_mul_pd(_mm256_permute4x64_pd(w, 0xff), sum);
    const __m256d q = _mm256_add_pd(_mm256_mul_pd(sv, w), _mm256_mul_pd(_mm256_set1_pd(L.beta), d));
    _mm256_storeu_pd(oa, _mm256_add_pd(_mm256_loadu_pd(oa), q));
    _mm256_storeu_pd(ob, _mm256_sub_pd(_mm256_loadu_pd(ob), q));
  }
}

}  // namespace partsim::fast
#endif
