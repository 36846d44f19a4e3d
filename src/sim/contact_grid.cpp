#include "sim/contact_grid.h"

#include <array>
#include <limits>

#include "core/parallel.h"

namespace partsim {

void ContactGrid::build(const double* p, std::size_t n, double cell) {
  inverseCell_ = 1.0 / cell;
  cell_.resize(n);
  bucket_.resize(n);
  // 1. Each point's cell, and the box of the occupied cells (min and max are exact).
  struct Box {
    Cell lo{std::numeric_limits<std::int32_t>::max(), std::numeric_limits<std::int32_t>::max(),
            std::numeric_limits<std::int32_t>::max()};
    Cell hi{std::numeric_limits<std::int32_t>::min(), std::numeric_limits<std::int32_t>::min(),
            std::numeric_limits<std::int32_t>::min()};
  };
  const Box box = parallel::reduceExact(
      n, parallel::kGrainParticles, Box{},
      [&](std::size_t b, std::size_t e) {
        Box r;
        for (std::size_t i = b; i < e; ++i)
          for (int d = 0; d < 3; ++d) {
            cell_[i][d] = cellOf(p[3 * i + d]);
            r.lo[d] = std::min(r.lo[d], cell_[i][d]);
            r.hi[d] = std::max(r.hi[d], cell_[i][d]);
          }
        return r;
      },
      [](Box a, const Box& b) {
        for (int d = 0; d < 3; ++d) {
          a.lo[d] = std::min(a.lo[d], b.lo[d]);
          a.hi[d] = std::max(a.hi[d], b.hi[d]);
        }
        return a;
      });
  min_ = box.lo;
  max_ = box.hi;
  // 2. The bucket table: T >= 2n, a power of two; dense when the box has at most T cells.
  std::size_t buckets = 1024;
  while (buckets < 2 * n) buckets *= 2;
  mask_ = buckets - 1;
  double cells = 1.0;
  for (int d = 0; d < 3; ++d)
    cells *= n > 0 ? static_cast<double>(max_[d]) - static_cast<double>(min_[d]) + 1.0 : 1.0;
  dense_ = cells <= static_cast<double>(buckets);
  for (int d = 0; d < 2; ++d)
    extent_[d] = n > 0 ? static_cast<std::uint64_t>(max_[d] - min_[d]) + 1 : 1;
  parallel::forRange(n, parallel::kGrainParticles, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) bucket_[i] = static_cast<std::uint32_t>(bucket(cell_[i]));
  });
  // 3. Counting sort by bucket, stable (points of a bucket in index order).
  start_.assign(buckets + 1, 0);
  for (std::size_t i = 0; i < n; ++i) ++start_[bucket_[i] + 1];
  for (std::size_t b = 0; b < buckets; ++b) start_[b + 1] += start_[b];
  order_.resize(n);
  sortedCell_.resize(n);
  std::vector<std::size_t>& next = scratch_;
  next.assign(start_.begin(), start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t q = next[bucket_[i]]++;
    order_[q] = static_cast<std::uint32_t>(i);
    sortedCell_[q] = cell_[i];
  }
}

}  // namespace partsim
