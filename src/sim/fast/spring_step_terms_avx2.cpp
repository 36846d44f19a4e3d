// spring_step_terms_avx2.cpp — the AVX2 copy of sim/fast/spring_step_terms.h: four springs at a
// time, spring j of the four in lane j. Each spring's l and l̇ are loaded as rows (x, y, z, and a
// masked-off 0) and transposed into lanes; the results are transposed back into rows. Lane by
// lane the operations of the plain C++ copy in the same order, so the same bits; the last
// count mod 4 springs go through the plain copy.
#include "sim/fast/spring_step_terms.h"

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>

#include "sim/fast/avx2_transpose.h"
#include "sim/forces/spring.h"

namespace partsim::fast {

namespace {

// a_j - b_j of particle 3-vectors (x, y, z, 0), without reading past the third element.
__attribute__((target("avx2"))) inline __m256d difference(const double* a, const double* b) {
  const __m256i xyz = _mm256_setr_epi64x(-1, -1, -1, 0);
  return _mm256_sub_pd(_mm256_maskload_pd(a, xyz), _mm256_maskload_pd(b, xyz));
}

// (a0 b0 + a1 b1) + a2 b2, lane by lane.
__attribute__((target("avx2"))) inline __m256d dot(const __m256d* a, const __m256d* b) {
  return _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(a[0], b[0]), _mm256_mul_pd(a[1], b[1])),
                       _mm256_mul_pd(a[2], b[2]));
}

}  // namespace

__attribute__((target("avx2"))) void detail::springStepTermsAvx2(const SpringDef* springs,
                                                                 std::size_t begin, std::size_t end,
                                                                 const double* x, const double* v,
                                                                 double h,
                                                                 const SpringStepTerms& out) {
  const __m256d zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.0);
  const __m256d sign = _mm256_set1_pd(-0.0);  // xor: unary minus
  const __m256d vh = _mm256_set1_pd(h), tiny = _mm256_set1_pd(1e-12);
  std::size_t k = begin;
  for (; k + 4 <= end; k += 4) {
    const SpringDef* s = springs + k;
    __m256d l[4], d[4];  // rows, then lanes: l[0] = the four springs' l_x, ...
    for (int j = 0; j < 4; ++j) {
      l[j] = difference(&x[3 * s[j].a], &x[3 * s[j].b]);
      d[j] = difference(&v[3 * s[j].a], &v[3 * s[j].b]);
    }
    avx2::transpose4(l);
    avx2::transpose4(d);
    const __m256d ks = _mm256_setr_pd(s[0].ks, s[1].ks, s[2].ks, s[3].ks);
    const __m256d kd = _mm256_setr_pd(s[0].kd, s[1].kd, s[2].kd, s[3].kd);
    const __m256d rest = _mm256_setr_pd(s[0].rest, s[1].rest, s[2].rest, s[3].rest);
    const __m256d len = _mm256_sqrt_pd(dot(l, l));
    const int small = _mm256_movemask_pd(_mm256_cmp_pd(len, tiny, _CMP_LT_OQ));
    // f_a = -mag l / |l|, mag = ks (|l| - r) + kd (l̇·l) / |l|.
    const __m256d mag = _mm256_add_pd(_mm256_mul_pd(ks, _mm256_sub_pd(len, rest)),
                                      _mm256_div_pd(_mm256_mul_pd(kd, dot(d, l)), len));
    const __m256d negMag = _mm256_xor_pd(mag, sign);
    __m256d fa[4], u[4];
    for (int c = 0; c < 3; ++c) {
      fa[c] = _mm256_div_pd(_mm256_mul_pd(negMag, l[c]), len);
      u[c] = _mm256_div_pd(l[c], len);
    }
    // α = h² ks (1 - t) + h kd, β = h² ks t, t = max(0, 1 - r/|l|).
    const __m256d t = _mm256_max_pd(_mm256_sub_pd(one, _mm256_div_pd(rest, len)), zero);
    const __m256d h2ks = _mm256_mul_pd(_mm256_mul_pd(vh, vh), ks);
    u[3] = _mm256_add_pd(_mm256_mul_pd(h2ks, _mm256_sub_pd(one, t)), _mm256_mul_pd(vh, kd));
    alignas(32) double beta[4];
    _mm256_store_pd(beta, _mm256_mul_pd(h2ks, t));
    __m256d df[4] = {zero, zero, zero, zero};
    if (out.df4) {
      // df_a = -ks ((u·l̇) u + t (l̇ - (u·l̇) u)) - (kd (u·0)) u.
      const __m256d zeros[3] = {zero, zero, zero};
      const __m256d kdUdldot = _mm256_mul_pd(kd, dot(u, zeros));
      const __m256d udl = dot(u, d), negKs = _mm256_xor_pd(ks, sign);
      for (int c = 0; c < 3; ++c) {
        const __m256d udlU = _mm256_mul_pd(udl, u[c]);
        const __m256d pdl = _mm256_sub_pd(d[c], udlU);
        df[c] = _mm256_sub_pd(_mm256_mul_pd(negKs, _mm256_add_pd(udlU, _mm256_mul_pd(t, pdl))),
                              _mm256_mul_pd(kdUdldot, u[c]));
      }
      avx2::transpose4(df);
    }
    fa[3] = zero;
    avx2::transpose4(fa);
    avx2::transpose4(u);  // rows (u, α)
    for (int j = 0; j < 4; ++j) {
      SpringLinearisation& L = out.lin[out.slot[k + static_cast<std::size_t>(j)]];
      L.a = static_cast<std::uint32_t>(s[j].a), L.b = static_cast<std::uint32_t>(s[j].b);
      const bool acts = !(small & (1 << j));
      out.acts[k + static_cast<std::size_t>(j)] = acts;
      _mm256_storeu_pd(L.u, acts ? u[j] : zero);  // u, α
      L.beta = acts ? beta[j] : 0.0;
      if (!acts) continue;
      _mm256_storeu_pd(&out.fa4[4 * (k + static_cast<std::size_t>(j))], fa[j]);
      if (out.df4) _mm256_storeu_pd(&out.df4[4 * (k + static_cast<std::size_t>(j))], df[j]);
    }
  }
  springStepTermsPortable(springs, k, end, x, v, h, out);
}

}  // namespace partsim::fast
#endif
