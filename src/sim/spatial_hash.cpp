#include "sim/spatial_hash.h"

#include <algorithm>
#include <cmath>

namespace partsim {
namespace {

// Cell coordinates are clamped to ±2^30 (and NaN goes to the lowest): points farther out
// share the outer cells, which costs distance tests there but loses no pair.
constexpr double kCellLimit = 1073741824.0;

std::int32_t cellOf(double x, double inverseCell) {
  const double c = std::floor(x * inverseCell);
  if (!(c > -kCellLimit)) return static_cast<std::int32_t>(-kCellLimit);
  return static_cast<std::int32_t>(std::min(c, kCellLimit));
}

}  // namespace

std::uint32_t SpatialHash::bucket(const std::int32_t* c) const {
  // Teschner et al. 2003, section 4.1: (x p1 xor y p2 xor z p3) mod table size.
  const std::uint32_t h = (static_cast<std::uint32_t>(c[0]) * 73856093u) ^
                          (static_cast<std::uint32_t>(c[1]) * 19349663u) ^
                          (static_cast<std::uint32_t>(c[2]) * 83492791u);
  return h & mask_;
}

void SpatialHash::findPairs(const double* points, std::size_t count, double radius,
                            std::vector<Pair>& out) {
  out.clear();
  // 1. Each point's cell; counting sort of the points into the buckets of their cells:
  // count, prefix sums, fill (walking backwards, so each bucket lists its points ascending).
  const double inverse = 1.0 / radius;
  cells_.resize(3 * count);
  for (std::size_t i = 0; i < 3 * count; ++i) cells_[i] = cellOf(points[i], inverse);
  std::size_t size = 16;
  while (size < 2 * count) size *= 2;
  mask_ = static_cast<std::uint32_t>(size - 1);
  start_.assign(size + 1, 0);
  for (std::size_t k = 0; k < count; ++k) ++start_[bucket(&cells_[3 * k])];
  for (std::size_t h = 1; h <= size; ++h) start_[h] += start_[h - 1];
  entries_.resize(count);
  for (std::size_t k = count; k-- > 0;) {
    const std::int32_t* c = &cells_[3 * k];
    entries_[--start_[bucket(c)]] = {static_cast<std::uint32_t>(k),
                                     {c[0], c[1], c[2]},
                                     {points[3 * k], points[3 * k + 1], points[3 * k + 2]}};
  }

  // 2. Each point against the points of its own cell with a larger index and of the 13 cells
  // of the half of its 26 neighbours that lie "ahead" (dz > 0, or dz = 0 and dy > 0, or
  // dz = dy = 0 and dx > 0): a point within the radius is at most one cell away on each
  // axis, and of two neighbouring cells exactly one is ahead of the other, so each pair is
  // found once. A bucket mixes cells: only the points of the cell asked for count.
  static constexpr std::int32_t kAhead[13][3] = {
      {1, 0, 0},  {-1, 1, 0}, {0, 1, 0}, {1, 1, 0},  {-1, -1, 1}, {0, -1, 1}, {1, -1, 1},
      {-1, 0, 1}, {0, 0, 1},  {1, 0, 1}, {-1, 1, 1}, {0, 1, 1},   {1, 1, 1}};
  const double r2 = radius * radius;
  const auto scan = [&](std::uint32_t a, const std::int32_t* c, bool sameCell) {
    const double* pa = &points[3 * a];
    const std::uint32_t h = bucket(c);
    for (std::uint32_t e = start_[h]; e < start_[h + 1]; ++e) {
      const Entry& x = entries_[e];
      if ((sameCell && x.point <= a) || x.cell[0] != c[0] || x.cell[1] != c[1] || x.cell[2] != c[2])
        continue;
      const double d[3] = {x.p[0] - pa[0], x.p[1] - pa[1], x.p[2] - pa[2]};
      if (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < r2)
        out.push_back({std::min(a, x.point), std::max(a, x.point)});
    }
  };
  for (std::uint32_t a = 0; a < count; ++a) {
    const std::int32_t* ca = &cells_[3 * a];
    scan(a, ca, true);
    for (const auto& d : kAhead) {
      const std::int32_t c[3] = {ca[0] + d[0], ca[1] + d[1], ca[2] + d[2]};
      scan(a, c, false);
    }
  }
}

}  // namespace partsim
