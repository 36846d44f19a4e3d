// cg_reductions.h — the inner products and reductions of the implicit step's conjugate
// gradients (implicit_euler.cpp) and of the multilevel preconditioner's coarse solve.
// What: dot(a, b) in kLanes = 8 interleaved partial sums (element i into sum i mod 8, the
// sums combined pairwise), and over long vectors chunkedSum: the sums of fixed chunks of
// kCgChunk doubles, added in chunk order, the chunks computed on the thread pool.
// Why this arithmetic: eight independent addition chains instead of one (a long dot product is
// not bound by the latency of its dependent additions, and the sums may sit in vector lanes),
// and a fixed association whatever the thread count or vector width.
// Limits: this IS the reference arithmetic of the CG, not a fast path beside one (a single
// chain would round differently); changing kLanes or kCgChunk changes every implicit result.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

#include "core/parallel.h"

namespace partsim::cg {

constexpr std::size_t kLanes = 8;
constexpr std::size_t kCgChunk = 4096;  // doubles per chunk of a long reduction
// The CG's loops run on the pool for systems of 2 parallel::kGrainSolverParticles particles or
// more (see docs/notes-solvers.md, cg_reductions).
constexpr std::size_t kGrainParticles = parallel::kGrainSolverParticles;
constexpr std::size_t kGrainDoubles = 3 * kGrainParticles;
constexpr std::size_t kGrainChunks = 3 * kGrainParticles / kCgChunk;

// aᵀb over n elements, in kLanes partial sums.
double dot(const double* a, const double* b, std::size_t n);
// The kLanes partial sums s combined pairwise, as dot combines them.
inline double combineLanes(const double* s) {
  return ((s[0] + s[1]) + (s[2] + s[3])) + ((s[4] + s[5]) + (s[6] + s[7]));
}

// dv += alpha p, r -= alpha q over n elements; returns |r|² summed as dot(r, r) sums it.
double stepAndNorm(double alpha, const double* p, const double* q, double* dv, double* r,
                   std::size_t n);

// Σ over [0, n) as chunkSum(begin, end) of each chunk of kCgChunk, added in chunk order
// (partial: scratch for the chunk sums). One chunk: chunkSum(0, n) itself.
template <typename ChunkSum>
double chunkedSum(std::size_t n, std::vector<double>& partial, ChunkSum&& chunkSum) {
  const std::size_t chunks = (n + kCgChunk - 1) / kCgChunk;
  if (chunks <= 1) return chunkSum(std::size_t{0}, n);
  partial.resize(chunks);
  parallel::forRange(chunks, kGrainChunks, [&](std::size_t b, std::size_t e) {
    for (std::size_t c = b; c < e; ++c)
      partial[c] = chunkSum(c * kCgChunk, std::min(n, (c + 1) * kCgChunk));
  });
  double sum = partial[0];
  for (std::size_t c = 1; c < chunks; ++c) sum += partial[c];
  return sum;
}

}  // namespace partsim::cg
