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
  for (std::size_t k = count; k-- > 0;)
    entries_[--start_[bucket(&cells_[3 * k])]] = static_cast<std::uint32_t>(k);

  // 2. Each point against the points of the 27 cells around its own (a point within the
  // radius is at most one cell away on each axis). A bucket mixes cells: only the points of
  // the cell asked for count, so no pair is found twice.
  const double r2 = radius * radius;
  for (std::uint32_t a = 0; a < count; ++a) {
    const std::int32_t* ca = &cells_[3 * a];
    const double* pa = &points[3 * a];
    const std::size_t first = out.size();
    std::int32_t c[3];
    for (c[2] = ca[2] - 1; c[2] <= ca[2] + 1; ++c[2])
      for (c[1] = ca[1] - 1; c[1] <= ca[1] + 1; ++c[1])
        for (c[0] = ca[0] - 1; c[0] <= ca[0] + 1; ++c[0]) {
          const std::uint32_t h = bucket(c);
          for (std::uint32_t e = start_[h]; e < start_[h + 1]; ++e) {
            const std::uint32_t b = entries_[e];
            const std::int32_t* cb = &cells_[3 * b];
            if (b <= a || cb[0] != c[0] || cb[1] != c[1] || cb[2] != c[2]) continue;
            const double* pb = &points[3 * b];
            const double d[3] = {pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]};
            if (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < r2) out.push_back({a, b});
          }
        }
    std::sort(out.begin() + static_cast<std::ptrdiff_t>(first), out.end(),
              [](const Pair& x, const Pair& y) { return x.b < y.b; });
  }
}

}  // namespace partsim
