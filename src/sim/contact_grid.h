// contact_grid.h — the broadphase of the particle contacts (sim/particle_contacts.h): a
// uniform grid of cubic cells, the points sorted by cell with a counting sort (Ericson,
// "Real-Time Collision Detection", 2005, §7.1; Green, "Particle Simulation using CUDA",
// 2010), built in O(n) time and memory. Cell (i, j, k) goes to bucket
// ((k - k0)·ny + (j - j0))·nx + (i - i0) mod T, where [i0, i0 + nx) × ... is the box of the
// occupied cells and T >= 2n a power of two. While that box has at most T cells (a compact
// scene) this is a dense grid: each row of cells is one contiguous run of the sorted points.
// A sparse scene (far-apart groups of points) wraps around, and a bucket may hold points of
// several cells, which a query tells apart by their cell coordinates. The order of the
// sorted points (by bucket, then by index) depends on the points alone: deterministic.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace partsim {

class ContactGrid {
 public:
  using Cell = std::array<std::int32_t, 3>;

  // Sorts the n points p[3i .. 3i + 2] into cells of side `cell` (> 0).
  void build(const double* p, std::size_t n, double cell);

  std::size_t size() const { return order_.size(); }
  // The index of the point at sorted position k.
  std::uint32_t point(std::size_t k) const { return order_[k]; }

  // fn(k) for every sorted position k >= first whose point lies in a cell that overlaps the
  // box [lo, hi] (first = k + 1 for a point k: each pair seen once, from its lower position).
  template <class Fn>
  void forEachFrom(std::size_t first, const double* lo, const double* hi, Fn&& fn) const {
    forEachRunFrom(first, lo, hi, [&](std::size_t b, std::size_t e) {
      for (std::size_t q = b; q < e; ++q) fn(q);
    });
  }
  // The same positions, in the same order, as runs: run(b, e) for consecutive sorted
  // positions [b, e) (a dense grid: a row of cells at once; a sparse one: one point at a
  // time), so that a caller can test a run's points in one branch-free loop.
  template <class Run>
  void forEachRunFrom(std::size_t first, const double* lo, const double* hi, Run&& run) const {
    Cell a, b;
    for (int d = 0; d < 3; ++d) {
      a[d] = std::max(cellOf(lo[d]), min_[d]);
      b[d] = std::min(cellOf(hi[d]), max_[d]);
      if (a[d] > b[d]) return;
    }
    for (std::int32_t k = a[2]; k <= b[2]; ++k)
      for (std::int32_t j = a[1]; j <= b[1]; ++j) {
        if (dense_) {  // the row's cells a[0] .. b[0] are consecutive buckets
          const std::size_t begin = std::max(start_[bucket({a[0], j, k})], first);
          const std::size_t end = start_[bucket({b[0], j, k}) + 1];
          if (begin < end) run(begin, end);
          continue;
        }
        for (std::int32_t i = a[0]; i <= b[0]; ++i) {
          const Cell c{i, j, k};
          const std::size_t bk = bucket(c), end = start_[bk + 1];
          for (std::size_t q = std::max(start_[bk], first); q < end; ++q)
            if (sortedCell_[q] == c) run(q, q + 1);
        }
      }
  }

 private:
  std::int32_t cellOf(double x) const {
    // Clamped: a point beyond ±2^30 cells shares the last cell (still exact, only slower).
    const double c = std::floor(x * inverseCell_);
    return static_cast<std::int32_t>(std::clamp(c, -1073741824.0, 1073741824.0));
  }
  std::size_t bucket(const Cell& c) const {
    const std::uint64_t key = (static_cast<std::uint64_t>(c[2] - min_[2]) * extent_[1] +
                               static_cast<std::uint64_t>(c[1] - min_[1])) *
                                  extent_[0] +
                              static_cast<std::uint64_t>(c[0] - min_[0]);
    return static_cast<std::size_t>(key & mask_);
  }

  double inverseCell_ = 1.0;
  Cell min_{}, max_{};
  std::uint64_t extent_[2] = {1, 1};   // nx, ny
  std::uint64_t mask_ = 0;             // T - 1
  bool dense_ = false;                 // the occupied box has at most T cells
  std::vector<Cell> cell_;             // per point, in index order
  std::vector<std::uint32_t> bucket_;  // per point
  std::vector<std::size_t>
      start_;  // T + 1: bucket b holds sorted positions [start_[b], start_[b + 1])
  std::vector<std::uint32_t> order_;  // sorted position -> point
  std::vector<Cell> sortedCell_;      // sorted position -> its cell
  std::vector<std::size_t> scratch_;  // the counting sort's next free position per bucket
};

}  // namespace partsim
