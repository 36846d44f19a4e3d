// swept_filter_avx2.cpp — the AVX2 copy of sim/fast/swept_filter.h, four candidates at a time
// in lanes 0 .. 3; lane by lane the operations of the plain C++ copy in the same order, so the
// same bits (a lane whose discriminant is negative takes a NaN root, as the plain copy does).
// Each candidate's four doubles (x, y, z, radius; the velocity) are loaded as a row and the
// four rows transposed into lanes. First pass: each run's candidates (a grid row holds a few:
// the lanes past the run's end repeat its first and are discarded). Second pass: the swept
// test on those kept, loaded by index.
#include "sim/fast/swept_filter.h"

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>

#include "sim/fast/transpose4_avx2.h"

namespace partsim::fast::detail {

namespace {

// The rows of bodies index[0..3] of a four-doubles-per-body array, as columns.
__attribute__((target("avx2"))) inline void columns(const double* base, const std::uint32_t* index,
                                                    __m256d r[4]) {
  for (int j = 0; j < 4; ++j) r[j] = _mm256_loadu_pd(base + 4 * std::size_t{index[j]});
  avx2::transpose4(r);
}

// For each 4-bit mask, its set lanes in increasing order (then zeros): a compaction by
// permutation, writing four indices and keeping popcount(mask) of them.
struct Lanes {
  alignas(16) std::int32_t lane[16][4];
};
constexpr Lanes kLanes = [] {
  Lanes t{};
  for (int m = 0; m < 16; ++m) {
    int c = 0;
    for (int j = 0; j < 4; ++j)
      if (m >> j & 1) t.lane[m][c++] = j;
  }
  return t;
}();

// Writes the lanes of v (4 indices) set in mask, in order, to out (room for 4); returns how
// many.
__attribute__((target("avx2"))) inline std::size_t compact(__m128i v, unsigned mask,
                                                           std::uint32_t* out) {
  const __m128i lanes = _mm_load_si128(reinterpret_cast<const __m128i*>(kLanes.lane[mask]));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(out),
                   _mm_castps_si128(_mm_permutevar_ps(_mm_castsi128_ps(v), lanes)));
  return static_cast<std::size_t>(__builtin_popcount(mask));
}

// (a0 b0 + a1 b1) + a2 b2, lane by lane.
__attribute__((target("avx2"))) inline __m256d dot(const __m256d* a, const __m256d* b) {
  return _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(a[0], b[0]), _mm256_mul_pd(a[1], b[1])),
                       _mm256_mul_pd(a[2], b[2]));
}

}  // namespace

__attribute__((target("avx2"))) std::size_t sweptCandidatesAvx2(const SweptBodies& b,
                                                                const SweptProbe& p,
                                                                const Run* runs, std::size_t count,
                                                                std::uint32_t* out) {
  __m256d at[3], v[3];
  for (int d = 0; d < 3; ++d) {
    at[d] = _mm256_set1_pd(p.x[d]);
    v[d] = _mm256_set1_pd(p.v[d]);
  }
  // 1. Within the reach, and a partner.
  const __m256d reach2 = _mm256_set1_pd(p.reach2), reach2Slow = _mm256_set1_pd(p.reach2Slow);
  const __m256d rankLimit = _mm256_set1_pd(p.rankLimit);
  const __m256d slowRank = _mm256_set1_pd(__builtin_inf());
  std::uint32_t near[kSweptBatch + 4];
  std::size_t m = 0;
  for (std::size_t r = 0; r < count; ++r) {
    const std::uint32_t begin = runs[r].begin, end = runs[r].end;
    for (std::uint32_t q = begin; q < end; q += 4) {
      const std::uint32_t width = end - q < 4 ? end - q : 4;
      std::uint32_t index[4];
      for (std::uint32_t j = 0; j < 4; ++j) index[j] = j < width ? q + j : q;
      __m256d x[4], rank;
      columns(b.shape, index, x);
      rank = _mm256_setr_pd(b.rank[index[0]], b.rank[index[1]], b.rank[index[2]], b.rank[index[3]]);
      __m256d d0[3];
      for (int d = 0; d < 3; ++d) d0[d] = _mm256_sub_pd(x[d], at[d]);
      const __m256d reach =
          _mm256_blendv_pd(reach2, reach2Slow, _mm256_cmp_pd(rank, slowRank, _CMP_EQ_OQ));
      const __m256d keep = _mm256_and_pd(_mm256_cmp_pd(dot(d0, d0), reach, _CMP_NGT_UQ),
                                         _mm256_cmp_pd(rank, rankLimit, _CMP_GT_OQ));
      const unsigned mask = static_cast<unsigned>(_mm256_movemask_pd(keep)) & ((1u << width) - 1);
      m += compact(_mm_loadu_si128(reinterpret_cast<const __m128i*>(index)), mask, near + m);
    }
  }
  if (m == 0) return 0;
  for (std::size_t t = m; t < m + 4; ++t) near[t] = near[0];  // the last group's spare lanes
  // 2. The swept test.
  const __m256d h = _mm256_set1_pd(p.h), radius = _mm256_set1_pd(p.radius);
  const __m256d factor = _mm256_set1_pd(p.nearFactor), zero = _mm256_setzero_pd();
  const __m256d one = _mm256_set1_pd(1.0), sign = _mm256_set1_pd(-0.0);
  std::size_t kept = 0;
  for (std::size_t g = 0; g < m; g += 4) {
    __m256d x[4], u[4];
    columns(b.shape, near + g, x);
    columns(b.motion, near + g, u);
    __m256d d0[3], dv[3];
    for (int d = 0; d < 3; ++d) {
      d0[d] = _mm256_sub_pd(x[d], at[d]);
      dv[d] = _mm256_mul_pd(h, _mm256_sub_pd(u[d], v[d]));
    }
    const __m256d r2 = dot(d0, d0);
    const __m256d distance = _mm256_mul_pd(factor, _mm256_add_pd(radius, x[3]));
    const __m256d c = _mm256_sub_pd(r2, _mm256_mul_pd(distance, distance));
    const __m256d a = dot(dv, dv), bb = dot(d0, dv);
    const __m256d disc = _mm256_sub_pd(_mm256_mul_pd(bb, bb), _mm256_mul_pd(a, c));
    const __m256d s =
        _mm256_div_pd(_mm256_sub_pd(_mm256_xor_pd(bb, sign), _mm256_sqrt_pd(disc)), a);
    const __m256d closing = _mm256_and_pd(
        _mm256_and_pd(_mm256_cmp_pd(a, zero, _CMP_GT_OQ), _mm256_cmp_pd(bb, zero, _CMP_NGE_UQ)),
        _mm256_and_pd(_mm256_cmp_pd(disc, zero, _CMP_NLT_UQ), _mm256_cmp_pd(s, one, _CMP_LE_OQ)));
    const std::size_t width = m - g < 4 ? m - g : 4;
    const unsigned mask = static_cast<unsigned>(_mm256_movemask_pd(
                              _mm256_or_pd(_mm256_cmp_pd(c, zero, _CMP_LE_OQ), closing))) &
                          ((1u << width) - 1);
    kept += compact(_mm_loadu_si128(reinterpret_cast<const __m128i*>(near + g)), mask, out + kept);
  }
  return kept;
}

}  // namespace partsim::fast::detail

#endif
