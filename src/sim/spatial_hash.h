// spatial_hash.h — which of n spheres of different radii overlap (for equal radii r/2: which
// points lie closer together than r), in O(n + pairs) for spheres that do not crowd into a few
// cells, never by testing all n² pairs. A uniform grid of cells, filled by counting sort into
// flat arrays so that each cell's spheres lie together (Müller, Ten Minute Physics 11,
// "spatial hashing"): the cells of the spheres' bounding box padded by one cell, one bucket
// each, where there are at most kDenseCells per sphere, else the cells hashed into a table of 2n
// buckets (Teschner et al. 2003, "Optimized Spatial Hashing for Collision Detection of Deformable
// Objects", section 4.1). Pairs come out once each, in an order fixed by the input alone.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace partsim {

class SpatialHash {
 public:
  struct Pair {
    std::uint32_t a, b;  // point indices, a < b
  };
  // Every pair of spheres that overlap, |p_a - p_b| < r_a + r_b, into `out` (a < b), each
  // once. Sphere k is centred at points[3k .. 3k + 2], radius radii[k] > 0. The spheres up to
  // a radius r_s are "small" (r_s: the kSmallQuantile quantile of the radii, or kSpread times
  // the smallest radius if that is more) and set the cells' edge, twice the largest small
  // radius: two small spheres that overlap lie in the same or neighbouring cells, and each
  // cell's small spheres are tested against each other and against those of the 13 cells
  // ahead of it (in dense cells, padded by one empty cell per side, those are 5 runs of
  // consecutive buckets, gathered once per cell). A larger sphere is tested against the spheres
  // that rank below it (smaller, or as large with a lower index) in every cell within 2 r_a of it,
  // so each pair is found once, by the larger sphere. Cost O(n + pairs + the cells around the large
  // spheres), at most O(n) per large sphere (then it is tested against every sphere).
  void findOverlaps(const double* points, const double* radii, std::size_t count,
                    std::vector<Pair>& out);

  static constexpr double kSmallQuantile = 0.75;
  static constexpr double kSpread = 1.25;
  static constexpr std::size_t kDenseCells = 8;

 private:
  // A sphere in its cell's run, with its position and radius at hand.
  struct Entry {
    double p[3];
    double r;
    std::uint32_t point;
  };
  // The spheres of one cell: entries_[begin, end), the small ones first (up to smallEnd),
  // each part ascending.
  struct Run {
    std::int32_t cell[3];
    std::uint32_t begin, smallEnd, end;
  };
  std::uint32_t bucket(const std::int32_t* cell) const;
  // Puts the spheres into the cells of edge `edge`, the cells into the buckets; the small
  // ones are those up to `small`.
  void fill(const double* points, const double* radii, std::size_t count, double edge,
            double small);
  // Chooses the buckets: dense over the cells' bounding box, or hashed; returns their number.
  std::size_t chooseBuckets(std::size_t count);
  const Run* find(const std::int32_t* cell) const;  // hashed: a cell's run; null if empty
  // The overlapping pairs of small spheres (step 1 of findOverlaps), into out[0 ...] (out
  // may be left longer); returns how many.
  std::size_t smallPairsDense(double small, std::vector<Pair>& out);
  std::size_t smallPairsHashed(std::vector<Pair>& out) const;
  // Tests entries_[i] against entries_[j0, j1); the pairs that overlap go to out[found ...]
  // (resized ahead; found counts them).
  void testBlock(std::uint32_t i, std::uint32_t j0, std::uint32_t j1, std::vector<Pair>& out,
                 std::size_t& found) const;
  // Writes the pair (a, b) to `slot` and returns whether they overlap (1) or not (0): the
  // caller keeps the slot only then, without a branch.
  static std::size_t overlapInto(const Entry& a, const Entry& b, Pair& slot) {
    const double d[3] = {b.p[0] - a.p[0], b.p[1] - a.p[1], b.p[2] - a.p[2]};
    const double reach = a.r + b.r;
    slot = {std::min(a.point, b.point), std::max(a.point, b.point)};
    return d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < reach * reach;
  }
  // The spheres of rank below a's within 2 r_a of it, tested against a; the pairs that
  // overlap go to out[found ...] (resized ahead; found counts them).
  void queryLarge(std::uint32_t a, const double* points, const double* radii,
                  std::vector<Pair>& out, std::size_t& found) const;

  double inverseEdge_ = 1.0;             // 1 / the cell edge
  std::vector<std::int32_t> cells_;      // 3 per point: its cell
  std::vector<std::uint32_t> order_;     // the points by bucket, then by cell, ascending
  std::vector<std::uint32_t> start_;     // bucket h holds order_[start_[h], start_[h + 1])
  std::vector<std::uint32_t> runStart_;  // and the runs runs_[runStart_[h], runStart_[h + 1])
  std::vector<Run> runs_;
  std::vector<Entry> entries_;       // in order_'s order
  std::vector<double> sortedRadii_;  // findOverlaps' scratch, for the quantile
  std::vector<Entry> near_;          // smallPairsDense's: a cell's spheres and its neighbours'
  // Dense buckets: the cells lo_ .. lo_ + dims_ - 1, x fastest. Hashed: mask_ = table size - 1
  // (a power of two).
  bool dense_ = false;
  std::int32_t lo_[3] = {0, 0, 0}, dims_[3] = {0, 0, 0};
  std::uint32_t mask_ = 0;
};

}  // namespace partsim
