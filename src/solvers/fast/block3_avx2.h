// block3_avx2.h — fast layer, internal to src/solvers/fast: 3×3 symmetric block products in
// one AVX2 register (lanes 0-2; lane 3 is scratch). C v is the sum of C's columns,
// (col0 v0 + col1 v1) + col2 v2, which lane by lane is applyBlock's and addBlockProduct's
// (c0 v0 + c3 v1) + c4 v2 etc. (block_jacobi.h, block_gauss_seidel.h): the same bits, with no
// fused multiply-add (the "avx2" target does not enable FMA). Include only where
// __x86_64__ and __GNUC__ are defined; call only where the CPU has AVX2.
#pragma once

#include <immintrin.h>

namespace partsim::fast::avx2 {

// C v for the symmetric block c (xx yy zz xy xz yz) and v broadcast in v0, v1, v2.
__attribute__((target("avx2"))) inline __m256d product(const double* c, __m256d v0, __m256d v1,
                                                       __m256d v2) {
  const __m256d lo = _mm256_loadu_pd(c), hi = _mm256_loadu_pd(c + 2);  // c0..c3, c2..c5
  const __m256d col0 = _mm256_blend_pd(_mm256_permute4x64_pd(lo, 0xfc),
                                       _mm256_permute4x64_pd(hi, 0xaa), 0x4);  // c0 c3 c4
  const __m256d col1 = _mm256_blend_pd(_mm256_permute4x64_pd(lo, 0xf7),
                                       _mm256_permute4x64_pd(hi, 0xff), 0x4);  // c3 c1 c5
  const __m256d col2 = _mm256_permute4x64_pd(hi, 0x0e);                        // c4 c5 c2
  return _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(col0, v0), _mm256_mul_pd(col1, v1)),
                       _mm256_mul_pd(col2, v2));
}
__attribute__((target("avx2"))) inline __m256d productOf(const double* c, const double* v) {
  return product(c, _mm256_set1_pd(v[0]), _mm256_set1_pd(v[1]), _mm256_set1_pd(v[2]));
}
__attribute__((target("avx2"))) inline __m256d productOf(const double* c, __m256d v) {
  return product(c, _mm256_permute4x64_pd(v, 0x00), _mm256_permute4x64_pd(v, 0x55),
                 _mm256_permute4x64_pd(v, 0xaa));
}
__attribute__((target("avx2"))) inline __m256d load3(const double* v) {
  return _mm256_maskload_pd(v, _mm256_set_epi64x(0, -1, -1, -1));
}
__attribute__((target("avx2"))) inline void store3(double* out, __m256d v) {
  _mm_storeu_pd(out, _mm256_castpd256_pd128(v));
  _mm_store_sd(out + 2, _mm256_extractf128_pd(v, 1));
}

}  // namespace partsim::fast::avx2
