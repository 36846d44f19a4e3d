// reach_filter.h — the first test of the particle contacts' detection (sim/particle_contacts.h)
// on a run of grid candidates: which of the points (px, py, pz)[q], q in [b, e), lie within
// the reach of a body at `at`, |x_q − at|² <= reach², computed as the reference does,
// ((x − a)² + (y − b)²) + (z − c)² in doubles, and kept where it is not above reach² (a NaN is
// kept, as the reference's `r2 > reach2` rejects it not). Branch-free: each candidate writes
// its index and advances the output by one if kept, two candidates at a time with SSE2 (the
// same operations on each lane, so the same bits as the scalar loop).
#pragma once

#include <cstddef>
#include <cstdint>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace partsim::fast {

// Writes the kept indices, in increasing order, to out (room for e − b); returns how many.
inline std::size_t withinReach(const double* px, const double* py, const double* pz, std::size_t b,
                               std::size_t e, const double* at, double reach2, std::uint32_t* out) {
  std::size_t count = 0, q = b;
#if defined(__SSE2__)
  const __m128d ax = _mm_set1_pd(at[0]), ay = _mm_set1_pd(at[1]), az = _mm_set1_pd(at[2]);
  const __m128d limit = _mm_set1_pd(reach2);
  for (; q + 2 <= e; q += 2) {
    const __m128d dx = _mm_sub_pd(_mm_loadu_pd(px + q), ax);
    const __m128d dy = _mm_sub_pd(_mm_loadu_pd(py + q), ay);
    const __m128d dz = _mm_sub_pd(_mm_loadu_pd(pz + q), az);
    __m128d r2 = _mm_mul_pd(dx, dx);
    r2 = _mm_add_pd(r2, _mm_mul_pd(dy, dy));
    r2 = _mm_add_pd(r2, _mm_mul_pd(dz, dz));
    const int keep = _mm_movemask_pd(_mm_cmpngt_pd(r2, limit));
    out[count] = static_cast<std::uint32_t>(q);
    count += static_cast<std::size_t>(keep & 1);
    out[count] = static_cast<std::uint32_t>(q + 1);
    count += static_cast<std::size_t>(keep >> 1);
  }
#endif
  for (; q < e; ++q) {
    const double dx = px[q] - at[0], dy = py[q] - at[1], dz = pz[q] - at[2];
    double r2 = dx * dx;
    r2 += dy * dy;
    r2 += dz * dz;
    out[count] = static_cast<std::uint32_t>(q);
    count += !(r2 > reach2);
  }
  return count;
}

}  // namespace partsim::fast
