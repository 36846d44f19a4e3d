// fast_paths.h — the one switch between partsim's reference paths and its fast paths.
// The reference path of each stage is the lecture's algorithm written plainly (a whole-system
// derivEval, an integrator over getState/setState/derivEval). A fast path (src/sim/fast/,
// src/solvers/fast/: particle blocks with fused force loops, in-place second-order steps)
// computes the same operations in the same order, so it gives the same bits; tests run both
// and compare. Each fast path asks enabled() in exactly one place.
// On by default; off for the whole process with setEnabled(false) or the environment
// variable PARTSIM_REFERENCE=1 (read once, at the first call).
#pragma once

#include <atomic>
#include <cstdlib>
#include <cstring>

namespace partsim::fast {

namespace detail {
inline std::atomic<bool> switchedOn{true};
inline bool environmentAllows() {
  static const bool allows = [] {
    const char* v = std::getenv("PARTSIM_REFERENCE");
    return v == nullptr || *v == '\0' || std::strcmp(v, "0") == 0;
  }();
  return allows;
}
}  // namespace detail

inline bool enabled() {
  return detail::environmentAllows() && detail::switchedOn.load(std::memory_order_relaxed);
}
inline void setEnabled(bool on) { detail::switchedOn.store(on, std::memory_order_relaxed); }

}  // namespace partsim::fast
