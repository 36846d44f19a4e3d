// transpose4_avx2.h — fast layer, internal to src/sim/fast: a 4×4 transpose of doubles in AVX2
// registers, rows to lanes and back (four records of four doubles each, record j in lane j),
// for the spring step terms, the contact sweeps and the run detection.
// Shuffles only: no arithmetic, so the bits move unchanged. Include only where __x86_64__ and
// __GNUC__ are defined; call only where the CPU has AVX2.
#pragma once

#include <immintrin.h>

namespace partsim::fast::avx2 {

// Rows r[0..3] (4 doubles each) to columns, in place: r[c] lane j = the old r[j] element c.
__attribute__((target("avx2"))) inline void transpose4(__m256d r[4]) {
  const __m256d t0 = _mm256_unpacklo_pd(r[0], r[1]), t1 = _mm256_unpackhi_pd(r[0], r[1]);
  const __m256d t2 = _mm256_unpacklo_pd(r[2], r[3]), t3 = _mm256_unpackhi_pd(r[2], r[3]);
  r[0] = _mm256_permute2f128_pd(t0, t2, 0x20);
  r[1] = _mm256_permute2f128_pd(t1, t3, 0x20);
  r[2] = _mm256_permute2f128_pd(t0, t2, 0x31);
  r[3] = _mm256_permute2f128_pd(t1, t3, 0x31);
}

}  // namespace partsim::fast::avx2
