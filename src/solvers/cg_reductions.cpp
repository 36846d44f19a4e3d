// cg_reductions.cpp — the lane-summed loops of cg_reductions.h, compiled for AVX2 and the
// baseline (core/multiversion.h: the same bits in both).
#include "solvers/cg_reductions.h"

#include "core/multiversion.h"

namespace partsim::cg {

PARTSIM_MULTIVERSION
double dot(const double* a, const double* b, std::size_t n) {
  double s[kLanes] = {};
  std::size_t i = 0;
  for (; i + kLanes <= n; i += kLanes)
    for (std::size_t k = 0; k < kLanes; ++k) s[k] += a[i + k] * b[i + k];
  for (std::size_t k = 0; i < n; ++i, ++k) s[k] += a[i] * b[i];
  return combineLanes(s);
}

PARTSIM_MULTIVERSION
double stepAndNorm(double alpha, const double* p, const double* q, double* dv, double* r,
                   std::size_t n) {
  double s[kLanes] = {};
  std::size_t i = 0;
  for (; i + kLanes <= n; i += kLanes)
    for (std::size_t k = 0; k < kLanes; ++k) {
      dv[i + k] += alpha * p[i + k];
      r[i + k] -= alpha * q[i + k];
      s[k] += r[i + k] * r[i + k];
    }
  for (std::size_t k = 0; i < n; ++i, ++k) {
    dv[i] += alpha * p[i];
    r[i] -= alpha * q[i];
    s[k] += r[i] * r[i];
  }
  return combineLanes(s);
}

}  // namespace partsim::cg
