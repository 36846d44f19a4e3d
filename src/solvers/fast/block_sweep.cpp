// block_sweep.cpp — fast/block_sweep.h.
#include "solvers/fast/block_sweep.h"

#include <atomic>

#include "core/fast_paths.h"

#if defined(__x86_64__) && defined(__GNUC__)
#include "solvers/fast/block3_avx2.h"
#define PARTSIM_BLOCK_SWEEP_AVX2 1
#endif

namespace partsim::fast {
namespace {
std::atomic<bool> portableSweeps{false};  // usePortableBlockSweeps (tests)
}

void usePortableBlockSweeps(bool on) { portableSweeps.store(on); }

#ifdef PARTSIM_BLOCK_SWEEP_AVX2
using avx2::load3;
using avx2::productOf;
using avx2::store3;

bool blockSweepsAvailable() {
  static const bool cpu = __builtin_cpu_supports("avx2");
  return cpu && fast::enabled() && !portableSweeps.load(std::memory_order_relaxed);
}

__attribute__((target("avx2"))) void forwardSweepFromZeroAvx2(const BlockGraph& g,
                                                              const double* dinv,
                                                              const double* edge, const double* r,
                                                              double* z, double* t) {
  const std::size_t n = g.nodes();
  for (std::size_t i = 0; i < 3 * n; ++i) t[i] = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    __m256d s = load3(&r[3 * i]);
    for (std::uint32_t k = g.start[i]; k < g.lowerEnd[i]; ++k)
      s = _mm256_add_pd(
          s, productOf(&edge[6 * std::size_t{g.edge[k]}], &z[3 * std::size_t{g.nbr[k]}]));
    const __m256d zi = productOf(&dinv[6 * i], s);
    store3(&z[3 * i], zi);
    for (std::uint32_t k = g.start[i]; k < g.lowerEnd[i]; ++k) {
      double* tj = &t[3 * std::size_t{g.nbr[k]}];
      store3(tj, _mm256_add_pd(load3(tj), productOf(&edge[6 * std::size_t{g.edge[k]}], zi)));
    }
  }
}

__attribute__((target("avx2"))) void backwardSweepAvx2(const BlockGraph& g, const double* dinv,
                                                       const double* edge, const double* r,
                                                       double* z) {
  for (std::size_t i = g.nodes(); i-- > 0;) {
    __m256d s = load3(&r[3 * i]);
    for (std::uint32_t k = g.start[i]; k < g.start[i + 1]; ++k)
      s = _mm256_add_pd(
          s, productOf(&edge[6 * std::size_t{g.edge[k]}], &z[3 * std::size_t{g.nbr[k]}]));
    store3(&z[3 * i], productOf(&dinv[6 * i], s));
  }
}
#else
bool blockSweepsAvailable() { return false; }
void forwardSweepFromZeroAvx2(const BlockGraph&, const double*, const double*, const double*,
                              double*, double*) {}
void backwardSweepAvx2(const BlockGraph&, const double*, const double*, const double*, double*) {}
#endif

}  // namespace partsim::fast
