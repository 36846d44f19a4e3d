// block_apply.cpp — fast/block_apply.h: the plain copy and the AVX2 copy.
#include "solvers/fast/block_apply.h"

#include <atomic>

#include "core/fast_paths.h"
#include "solvers/block_jacobi.h"

#if defined(__x86_64__) && defined(__GNUC__)
#include "solvers/fast/block3_avx2.h"
#define PARTSIM_BLOCK_APPLY_AVX2 1
#endif

namespace partsim::fast {
namespace {

std::atomic<bool> portableApply{false};  // usePortableBlockApply (tests)

void applyOne(const double* inv, const double* r, const std::int32_t* agg, const double* zc,
              double* z, std::size_t i) {
  applyBlock(&inv[6 * i], &r[3 * i], &z[3 * i]);
  if (agg[i] >= 0)
    for (std::size_t c = 0; c < 3; ++c)
      z[3 * i + c] += zc[3 * static_cast<std::size_t>(agg[i]) + c];
}

#ifdef PARTSIM_BLOCK_APPLY_AVX2
// All but the last particle of the range: each 4-wide store also writes the next particle's
// first entry, which that particle then overwrites (so the ranges of other threads are never
// touched); the correction is loaded with a mask (its last aggregate ends the array).
__attribute__((target("avx2"))) void rangeAvx2(const double* inv, const double* r,
                                               const std::int32_t* agg, const double* zc, double* z,
                                               std::size_t begin, std::size_t end) {
  for (std::size_t i = begin; i + 1 < end; ++i) {
    __m256d zi = avx2::productOf(&inv[6 * i], &r[3 * i]);
    if (agg[i] >= 0) zi = _mm256_add_pd(zi, avx2::load3(&zc[3 * static_cast<std::size_t>(agg[i])]));
    _mm256_storeu_pd(&z[3 * i], zi);
  }
  if (begin < end) applyOne(inv, r, agg, zc, z, end - 1);
}
#endif

}  // namespace

void usePortableBlockApply(bool on) { portableApply.store(on); }

void blockJacobiPlusCorrection(const double* inv, const double* r, const std::int32_t* agg,
                               const double* zc, double* z, std::size_t begin, std::size_t end) {
#ifdef PARTSIM_BLOCK_APPLY_AVX2
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (avx2 && fast::enabled() && !portableApply.load(std::memory_order_relaxed)) {
    rangeAvx2(inv, r, agg, zc, z, begin, end);
    return;
  }
#endif
  for (std::size_t i = begin; i < end; ++i) applyOne(inv, r, agg, zc, z, i);
}

}  // namespace partsim::fast
