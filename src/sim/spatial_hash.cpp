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

bool sameCell(const std::int32_t* a, const std::int32_t* b) {
  return a[0] == b[0] && a[1] == b[1] && a[2] == b[2];
}

bool cellBefore(const std::int32_t* a, const std::int32_t* b) {
  if (a[2] != b[2]) return a[2] < b[2];
  return a[1] != b[1] ? a[1] < b[1] : a[0] < b[0];
}

// The 13 cells ahead of a cell: the half of its 26 neighbours with dz > 0, or dz = 0 and
// dy > 0, or dz = dy = 0 and dx > 0. Of two neighbouring cells exactly one is ahead of the
// other, so a pair in neighbouring cells is found once, from the cell behind.
constexpr std::int32_t kAhead[13][3] = {{1, 0, 0},  {-1, 1, 0}, {0, 1, 0},  {1, 1, 0}, {-1, -1, 1},
                                        {0, -1, 1}, {1, -1, 1}, {-1, 0, 1}, {0, 0, 1}, {1, 0, 1},
                                        {-1, 1, 1}, {0, 1, 1},  {1, 1, 1}};

}  // namespace

std::uint32_t SpatialHash::bucket(const std::int32_t* c) const {
  if (dense_)
    return static_cast<std::uint32_t>((c[0] - lo_[0]) +
                                      dims_[0] * ((c[1] - lo_[1]) + dims_[1] * (c[2] - lo_[2])));
  // Teschner et al. 2003, section 4.1: (x p1 xor y p2 xor z p3) mod table size.
  const std::uint32_t h = (static_cast<std::uint32_t>(c[0]) * 73856093u) ^
                          (static_cast<std::uint32_t>(c[1]) * 19349663u) ^
                          (static_cast<std::uint32_t>(c[2]) * 83492791u);
  return h & mask_;
}

std::size_t SpatialHash::chooseBuckets(std::size_t count) {
  std::int32_t hi[3];
  for (int k = 0; k < 3; ++k) lo_[k] = hi[k] = count ? cells_[k] : 0;
  for (std::size_t i = 0; i < count; ++i)
    for (int k = 0; k < 3; ++k) {
      lo_[k] = std::min(lo_[k], cells_[3 * i + k]);
      hi[k] = std::max(hi[k], cells_[3 * i + k]);
    }
  // Dense: the box padded by one empty cell on every side, so that every neighbour of an
  // occupied cell is in the grid (no bounds checks in findOverlaps).
  double padded = 1.0;
  for (int k = 0; k < 3; ++k)
    padded *= static_cast<double>(hi[k]) - static_cast<double>(lo_[k]) + 3.0;
  dense_ = padded <= static_cast<double>(kDenseCells * std::max<std::size_t>(count, 64));
  if (dense_) {
    for (int k = 0; k < 3; ++k) {
      --lo_[k];
      dims_[k] = hi[k] - lo_[k] + 2;
    }
    return static_cast<std::size_t>(padded);
  }
  std::size_t size = 16;
  while (size < 2 * count) size *= 2;
  mask_ = static_cast<std::uint32_t>(size - 1);
  return size;
}

void SpatialHash::fill(const double* points, const double* radii, std::size_t count, double edge,
                       double small) {
  // Each point's cell; counting sort of the points into the buckets of their cells: count,
  // prefix sums, fill (walking backwards, so each bucket lists its points ascending).
  inverseEdge_ = 1.0 / edge;
  cells_.resize(3 * count);
  for (std::size_t i = 0; i < 3 * count; ++i) cells_[i] = cellOf(points[i], inverseEdge_);
  const std::size_t size = chooseBuckets(count);
  start_.assign(size + 1, 0);
  for (std::size_t k = 0; k < count; ++k) ++start_[bucket(&cells_[3 * k])];
  for (std::size_t h = 1; h <= size; ++h) start_[h] += start_[h - 1];
  order_.resize(count);
  for (std::size_t k = count; k-- > 0;)
    order_[--start_[bucket(&cells_[3 * k])]] = static_cast<std::uint32_t>(k);
  // A hashed bucket may hold several cells: a stable sort by cell, and in each cell the
  // small spheres first, makes each cell's points a run.
  const auto before = [&](std::uint32_t a, std::uint32_t b) {
    const std::int32_t *ca = &cells_[3 * a], *cb = &cells_[3 * b];
    if (!sameCell(ca, cb)) return cellBefore(ca, cb);
    return radii[a] <= small && !(radii[b] <= small);
  };
  runs_.clear();
  runStart_.resize(size + 1);
  entries_.resize(count);
  for (std::size_t h = 0; h < size; ++h) {
    runStart_[h] = static_cast<std::uint32_t>(runs_.size());
    const auto first = order_.begin() + start_[h], last = order_.begin() + start_[h + 1];
    if (last - first > 32) {
      std::stable_sort(first, last, before);
    } else {
      for (auto i = first + 1; i < last; ++i)  // insertion sort, stable
        for (auto j = i; j > first && before(*j, *(j - 1)); --j) std::iter_swap(j, j - 1);
    }
    for (std::uint32_t e = start_[h]; e < start_[h + 1]; ++e) {
      const std::uint32_t k = order_[e];
      const std::int32_t* c = &cells_[3 * k];
      if (e == start_[h] || !sameCell(c, runs_.back().cell))
        runs_.push_back({{c[0], c[1], c[2]}, e, e, e});
      Run& run = runs_.back();
      run.end = e + 1;
      if (radii[k] <= small) run.smallEnd = e + 1;
      entries_[e] = {{points[3 * k], points[3 * k + 1], points[3 * k + 2]}, radii[k], k};
    }
  }
  runStart_[size] = static_cast<std::uint32_t>(runs_.size());
}

const SpatialHash::Run* SpatialHash::find(const std::int32_t* cell) const {
  const std::uint32_t h = bucket(cell);
  for (std::uint32_t i = runStart_[h]; i < runStart_[h + 1]; ++i)
    if (sameCell(runs_[i].cell, cell)) return &runs_[i];
  return nullptr;
}

void SpatialHash::findOverlaps(const double* points, const double* radii, std::size_t count,
                               std::vector<Pair>& out) {
  out.clear();
  if (count == 0) return;
  // The small spheres' radius: the kSmallQuantile quantile, or kSpread × the smallest (NaN
  // ranks last), and the largest radius up to it.
  sortedRadii_.assign(radii, radii + count);
  for (double& r : sortedRadii_)
    if (std::isnan(r)) r = INFINITY;
  const auto q = sortedRadii_.begin() +
                 static_cast<std::ptrdiff_t>(kSmallQuantile * static_cast<double>(count - 1));
  std::nth_element(sortedRadii_.begin(), q, sortedRadii_.end());
  const double limit =
      std::max(*q, kSpread * *std::min_element(sortedRadii_.begin(), sortedRadii_.end()));
  double small = 0.0;
  for (std::size_t k = 0; k < count; ++k)
    if (radii[k] <= limit) small = std::max(small, radii[k]);
  fill(points, radii, count, 2.0 * small, small);

  std::size_t found = dense_ ? smallPairsDense(small, out) : smallPairsHashed(out);
  for (std::uint32_t a = 0; a < count; ++a)
    if (!(radii[a] <= small)) queryLarge(a, points, radii, out, found);
  out.resize(found);
}

// Two small spheres that overlap are less than 2 r_s, one cell edge, apart: in the same cell or
// in one cell and one of the 13 ahead of it. Each test writes its pair and keeps it (found + 1)
// only if the spheres overlap, without a branch on the outcome.
inline void SpatialHash::testBlock(std::uint32_t i, std::uint32_t j0, std::uint32_t j1,
                                   std::vector<Pair>& out, std::size_t& found) const {
  if (out.size() < found + (j1 - j0)) out.resize(2 * (found + (j1 - j0)));
  const Entry& a = entries_[i];
  for (std::uint32_t j = j0; j < j1; ++j) found += overlapInto(a, entries_[j], out[found]);
}

std::size_t SpatialHash::smallPairsHashed(std::vector<Pair>& out) const {
  std::size_t found = 0;
  for (const Run& run : runs_) {
    if (run.smallEnd == run.begin) continue;
    for (std::uint32_t i = run.begin; i < run.smallEnd; ++i)
      testBlock(i, i + 1, run.smallEnd, out, found);
    for (const auto& dc : kAhead) {
      const std::int32_t c[3] = {run.cell[0] + dc[0], run.cell[1] + dc[1], run.cell[2] + dc[2]};
      const Run* other = find(c);
      if (!other) continue;
      for (std::uint32_t i = run.begin; i < run.smallEnd; ++i)
        testBlock(i, other->begin, other->smallEnd, out, found);
    }
  }
  return found;
}

std::size_t SpatialHash::smallPairsDense(double small, std::vector<Pair>& out) {
  // Dense cells are buckets in x-fastest order, so the 13 cells ahead are 5 runs of
  // consecutive buckets, whose spheres lie together in entries_: the next cell in x, and the
  // three cells x - 1 .. x + 1 of the rows (y + 1, z), (y - 1, z + 1), (y, z + 1) and
  // (y + 1, z + 1). Per cell, its small spheres and then the small ones of those runs are
  // gathered into near_ (large ones left out), and the cell's t-th small sphere is tested
  // against near_[t + 1 ...]: one loop per sphere.
  const auto row = static_cast<std::uint32_t>(dims_[0]);
  const std::uint32_t slab = row * static_cast<std::uint32_t>(dims_[1]);
  const std::uint32_t ranges[5][2] = {{1, 2},
                                      {row - 1, row + 2},
                                      {slab - row - 1, slab - row + 2},
                                      {slab - 1, slab + 2},
                                      {slab + row - 1, slab + row + 2}};
  std::size_t found = 0;
  for (const Run& run : runs_) {
    if (run.smallEnd == run.begin) continue;
    const std::uint32_t h = bucket(run.cell);  // inside the padding: h - 1 .. h + slab + row + 1
    const std::uint32_t own = run.smallEnd - run.begin;
    std::size_t most = own;  // near_ only grows: no zeroing per cell
    for (const auto& [from, to] : ranges) most += start_[h + to] - start_[h + from];
    if (near_.size() < most) near_.resize(2 * most);
    std::copy(entries_.begin() + run.begin, entries_.begin() + run.smallEnd, near_.begin());
    std::size_t count = own;
    for (const auto& [from, to] : ranges) {
      const std::uint32_t j0 = start_[h + from], j1 = start_[h + to];
      for (std::uint32_t j = j0; j < j1; ++j) {
        near_[count] = entries_[j];
        count += entries_[j].r <= small;
      }
    }
    if (out.size() < found + count * own) out.resize(2 * (found + count * own));
    for (std::size_t t = 0; t < own; ++t) {
      const Entry& a = near_[t];
      for (std::size_t j = t + 1; j < count; ++j) found += overlapInto(a, near_[j], out[found]);
    }
  }
  return found;
}

void SpatialHash::queryLarge(std::uint32_t a, const double* points, const double* radii,
                             std::vector<Pair>& out, std::size_t& found) const {
  // Sphere a finds the spheres that rank below it (r_b < r_a, or r_b = r_a and b < a): those
  // that overlap it are less than r_a + r_b <= 2 r_a away, in the cells that the box
  // p_a ± 2 r_a touches. Where that box holds more cells than there are spheres, every
  // sphere is tested instead. As in testBlock, each test writes its pair and keeps it only
  // if it ranks below and overlaps, without a branch on the outcome.
  const double ra = radii[a];
  const double* pa = &points[3 * a];
  const auto scan = [&](std::uint32_t e0, std::uint32_t e1) {
    if (out.size() < found + (e1 - e0)) out.resize(2 * (found + (e1 - e0)));
    for (std::uint32_t e = e0; e < e1; ++e) {
      const Entry& x = entries_[e];
      const double d[3] = {x.p[0] - pa[0], x.p[1] - pa[1], x.p[2] - pa[2]};
      const double reach = ra + x.r;
      out[found] = {std::min(a, x.point), std::max(a, x.point)};
      found += (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < reach * reach) &
               ((x.r < ra) | ((x.r == ra) & (x.point < a)));
    }
  };
  std::int32_t lo[3], hi[3];
  double cells = 1.0;
  for (int k = 0; k < 3; ++k) {
    lo[k] = cellOf(pa[k] - 2.0 * ra, inverseEdge_);
    hi[k] = cellOf(pa[k] + 2.0 * ra, inverseEdge_);
    cells *= static_cast<double>(hi[k]) - static_cast<double>(lo[k]) + 1.0;
  }
  if (!(cells <= static_cast<double>(entries_.size()))) {
    scan(0, static_cast<std::uint32_t>(entries_.size()));
  } else if (dense_) {  // the box's rows of cells, clipped to the grid: runs of buckets
    bool inside = true;
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::max(lo[k], lo_[k]);
      hi[k] = std::min(hi[k], lo_[k] + dims_[k] - 1);
      inside = inside && lo[k] <= hi[k];
    }
    for (std::int32_t z = lo[2]; inside && z <= hi[2]; ++z)
      for (std::int32_t y = lo[1]; y <= hi[1]; ++y) {
        const std::int32_t first[3] = {lo[0], y, z}, last[3] = {hi[0], y, z};
        scan(start_[bucket(first)], start_[bucket(last) + 1]);
      }
  } else {
    std::int32_t c[3];
    for (c[2] = lo[2]; c[2] <= hi[2]; ++c[2])
      for (c[1] = lo[1]; c[1] <= hi[1]; ++c[1])
        for (c[0] = lo[0]; c[0] <= hi[0]; ++c[0])
          if (const Run* run = find(c)) scan(run->begin, run->end);
  }
}

}  // namespace partsim
