// parallel.h — deterministic data-parallel loops for the simulation, on one process-wide
// ThreadPool (thread_pool.h). The rule that makes a result independent of the thread count:
//   forRange(n, grain, body)   body(begin, end) on contiguous, disjoint ranges covering
//                              [0, n): only for loops whose items are independent (each
//                              writes its own outputs, reads no other item's), so any split
//                              computes exactly the same values as one pass.
//   reduce / sum               partial results of FIXED chunks of `chunk` items (never
//                              depending on the thread count), combined in chunk order:
//                              floating-point sums (energies).
//   sumCounts, findFirst        exact combinations (integer sums, the first index found),
//                              over forRange's ranges.
// Loops shorter than about two grains run inline on the calling thread (the same code, so
// the same bits). setThreads(1) runs everything inline; it is the library's default.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstring>
#include <memory>
#include <vector>

#include "core/thread_pool.h"

namespace partsim::parallel {

namespace detail {
struct State {
  std::unique_ptr<ThreadPool> pool = std::make_unique<ThreadPool>(1);
  std::size_t grainOverride = 0;
};
inline State& state() {
  static State s;
  return s;
}
}  // namespace detail

// Threads the simulation uses (>= 1). Call between runs, not while a loop is running.
inline void setThreads(int n) {
  n = std::max(1, n);
  auto& s = detail::state();
  if (s.pool->size() != n) {
    s.pool.reset();
    s.pool = std::make_unique<ThreadPool>(n);
  }
}
inline int threads() { return detail::state().pool->size(); }

// Testing: every forRange uses this grain instead of its own (0: their own), so small
// scenes split their loops too. Changes no result (only where the ranges are cut).
inline void setGrainOverride(std::size_t grain) { detail::state().grainOverride = grain; }
inline std::size_t grainOverride() { return detail::state().grainOverride; }

// Ranges per thread: a few, so that when the OS runs a worker late (a busy machine, or the
// renderer's threads beside the simulation) the other threads take over its ranges and
// nobody waits long for a range that has not started.
inline constexpr std::size_t kPartsPerThread = 4;

// How many ranges forRange(n, grain, ...) cuts (1: it runs inline): min(n / grain,
// kPartsPerThread · threads), or 1 on one thread.
inline std::size_t parts(std::size_t n, std::size_t grain) {
  auto& s = detail::state();
  const auto threads = static_cast<std::size_t>(s.pool->size());
  if (threads == 1) return 1;
  const std::size_t g = std::max<std::size_t>(1, s.grainOverride ? s.grainOverride : grain);
  return std::max<std::size_t>(1, std::min(kPartsPerThread * threads, n / g));
}

// Calls body(begin, end) on parts(n, grain) contiguous ranges of [0, n) in parallel (range k
// of P: [k n / P, (k + 1) n / P)); one range, inline, when that is 1.
template <typename Body>
void forRange(std::size_t n, std::size_t grain, Body&& body) {
  if (n == 0) return;
  const std::size_t count = parts(n, grain);
  if (count <= 1) {
    body(std::size_t{0}, n);
    return;
  }
  auto part = [&](int k) {
    const auto kk = static_cast<std::size_t>(k);
    const std::size_t b = n * kk / count, e = n * (kk + 1) / count;
    if (b < e) body(b, e);
  };
  detail::state().pool->run(static_cast<int>(count), PartFn(part));
}

// combine(...combine(map(chunk 0), map(chunk 1))..., map(chunk C-1)), where chunk c =
// [c·chunk, min(n, (c+1)·chunk)): the same operations whatever the thread count. `empty`
// when n = 0.
template <typename T, typename Map, typename Combine>
T reduce(std::size_t n, std::size_t chunk, T empty, Map&& map, Combine&& combine) {
  if (n == 0) return empty;
  chunk = std::max<std::size_t>(1, chunk);
  const std::size_t chunks = (n + chunk - 1) / chunk;
  if (chunks == 1) return map(std::size_t{0}, n);
  std::vector<T> partial(chunks);
  forRange(chunks, 1, [&](std::size_t b, std::size_t e) {
    for (std::size_t c = b; c < e; ++c) partial[c] = map(c * chunk, std::min(n, (c + 1) * chunk));
  });
  T acc = partial[0];
  for (std::size_t c = 1; c < chunks; ++c) acc = combine(acc, partial[c]);
  return acc;
}

// Σ over fixed chunks: map(begin, end) returns a chunk's sum (accumulated from 0 in index
// order); the chunk sums are added in chunk order. For n <= chunk, exactly the plain loop.
template <typename Map>
double sum(std::size_t n, std::size_t chunk, Map&& map) {
  return reduce(n, chunk, 0.0, map, [](double a, double b) { return a + b; });
}

// combine over body(begin, end) of forRange's ranges, in range order: only for exact
// combinations (integer sums, min, or), where the ranges may be cut anywhere.
template <typename T, typename Body, typename Combine>
T reduceExact(std::size_t n, std::size_t grain, T empty, Body&& body, Combine&& combine) {
  if (n == 0) return empty;
  const std::size_t count = parts(n, grain);
  if (count <= 1) return body(std::size_t{0}, n);
  std::vector<T> partial(count, empty);
  auto part = [&](int k) {
    const auto kk = static_cast<std::size_t>(k);
    const std::size_t b = n * kk / count, e = n * (kk + 1) / count;
    if (b < e) partial[kk] = body(b, e);
  };
  detail::state().pool->run(static_cast<int>(count), PartFn(part));
  T acc = partial[0];
  for (std::size_t k = 1; k < count; ++k) acc = combine(acc, partial[k]);
  return acc;
}

// Σ body(begin, end) of integer counts (exact, so over forRange's ranges).
template <typename T, typename Body>
T sumCounts(std::size_t n, std::size_t grain, Body&& body) {
  return reduceExact(n, grain, T{}, body, [](T a, T b) { return a + b; });
}

// The smallest i < n with pred(i), or n: what a sequential scan finds first.
template <typename Pred>
std::size_t findFirst(std::size_t n, std::size_t grain, Pred&& pred) {
  return reduceExact(
      n, grain, n,
      [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i)
          if (pred(i)) return i;
        return n;
      },
      [](std::size_t a, std::size_t b) { return std::min(a, b); });
}

// Parallel memcpy and fill of n doubles.
inline void copy(const double* src, std::size_t n, double* dst) {
  forRange(n, 1 << 15, [&](std::size_t b, std::size_t e) {
    std::memcpy(dst + b, src + b, (e - b) * sizeof(double));
  });
}
inline void fill(double* dst, std::size_t n, double value) {
  forRange(n, 1 << 15, [&](std::size_t b, std::size_t e) { std::fill(dst + b, dst + e, value); });
}

// Grains (items per part at least) for the simulation's loops: a part should take a few
// microseconds, well above what handing it to a spinning worker costs.
inline constexpr std::size_t kGrainParticles = 4096;  // light per-particle loops
inline constexpr std::size_t kGrainDoubles = 3 * kGrainParticles;
inline constexpr std::size_t kGrainHeavy = 512;  // per-particle loops with sqrt, sin, ...
inline constexpr std::size_t kChunk = 4096;      // fixed reduction chunk (never thread-dependent)
// The loops of an implicit solve over its CG vectors (ImplicitEuler's, ParticleSystem's
// filter and systemProduct), a few per CG iteration: they go to the pool only from
// 2 × this many particles. Below, the vectors (up to ~400 KB) stay in one core's cache, and
// moving them to another core at every loop costs more than it saves.
// (measurements: docs/notes-render-io.md#parallelh)
inline constexpr std::size_t kGrainSolverParticles = 16384;

}  // namespace partsim::parallel
