// spatial_hash.h — which of n points lie closer together than a radius r, in O(n + pairs)
// for points that do not crowd into a few cells, never by testing all n² pairs. A uniform grid
// of cells of edge r, hashed into a table of 2n buckets (Teschner et al. 2003, "Optimized
// Spatial Hashing for Collision Detection of Deformable Objects", section 4.1), filled by
// counting sort into two flat arrays, each point queried against the 27 cells around its own
// (Müller, Ten Minute Physics 11, "spatial hashing"), each point querying its own cell and
// the 13 neighbouring cells ahead of it. Pairs come out once each, in an order fixed by the
// input alone (by the first point found, then by cell).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace partsim {

class SpatialHash {
 public:
  struct Pair {
    std::uint32_t a, b;  // point indices, a < b
  };
  // Every pair of points with |p_a - p_b| < radius into `out` (a < b), each once. Point k is
  // points[3k .. 3k + 2]; radius > 0. Keeps its tables for the next call.
  void findPairs(const double* points, std::size_t count, double radius, std::vector<Pair>& out);

 private:
  std::uint32_t bucket(const std::int32_t* cell) const;

  // A point in its bucket, with its cell and position at hand (the query reads them in the
  // bucket's order, not scattered over the input).
  struct Entry {
    std::uint32_t point;
    std::int32_t cell[3];
    double p[3];
  };
  std::vector<std::int32_t> cells_;   // 3 per point: its cell
  std::vector<std::uint32_t> start_;  // bucket h holds entries_[start_[h], start_[h + 1])
  std::vector<Entry> entries_;        // by bucket, each bucket's points ascending
  std::uint32_t mask_ = 0;            // table size - 1 (a power of two)
};

}  // namespace partsim
