// test_spatial_hash.cpp — the broadphase of cloth self-collision (sim/spatial_hash.h).
// Invariant: findOverlaps lists exactly the pairs of overlapping spheres that a brute-force
// test of every pair finds, each once with a < b, the same twice — for spheres of one radius
// (points closer than twice it) at several densities, for points on a grid at exactly the
// distance (not closer: left out), far from the origin beyond the clamped cells, at negative
// coordinates and spread too far for the dense grid (hashed cells); for radii that differ
// (small and large spheres, one larger than the whole cloud), in hashed and in dense cells.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "sim/random.h"
#include "sim/spatial_hash.h"

using namespace partsim;

namespace {

using Pairs = std::vector<std::pair<std::uint32_t, std::uint32_t>>;

Pairs bruteForce(const std::vector<double>& p, const std::vector<double>& r) {
  Pairs out;
  const auto n = static_cast<std::uint32_t>(p.size() / 3);
  for (std::uint32_t a = 0; a < n; ++a)
    for (std::uint32_t b = a + 1; b < n; ++b) {
      const double d[3] = {p[3 * b] - p[3 * a], p[3 * b + 1] - p[3 * a + 1],
                           p[3 * b + 2] - p[3 * a + 2]};
      const double reach = r[a] + r[b];
      if (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < reach * reach) out.emplace_back(a, b);
    }
  return out;
}

// Every point's radius half the distance: points closer than `distance` overlap.
std::vector<double> halves(const std::vector<double>& p, double distance) {
  return std::vector<double>(p.size() / 3, 0.5 * distance);
}
Pairs bruteForce(const std::vector<double>& p, double distance) {
  return bruteForce(p, halves(p, distance));
}

// The hash's pairs, sorted (after checking a < b, none twice, and the same on a second call).
Pairs hashed(SpatialHash& hash, const std::vector<double>& p, const std::vector<double>& r) {
  std::vector<SpatialHash::Pair> found;
  hash.findOverlaps(p.data(), r.data(), p.size() / 3, found);
  Pairs out, again;
  for (const auto& q : found) {
    EXPECT_LT(q.a, q.b);
    out.emplace_back(q.a, q.b);
  }
  hash.findOverlaps(p.data(), r.data(), p.size() / 3, found);
  for (const auto& q : found) again.emplace_back(q.a, q.b);
  EXPECT_EQ(again, out);  // the same order every time
  std::sort(out.begin(), out.end());
  EXPECT_EQ(std::adjacent_find(out.begin(), out.end()), out.end()) << "a pair found twice";
  return out;
}
Pairs hashed(SpatialHash& hash, const std::vector<double>& p, double distance) {
  return hashed(hash, p, halves(p, distance));
}

}  // namespace

TEST(SpatialHash, FindsExactlyThePairsWithinTheRadiusInOrder) {
  Pcg32 rng(7);
  SpatialHash hash;                            // reused across calls, as the stage does
  for (const double side : {0.3, 1.0, 3.0}) {  // 800 points in cubes of 3 densities
    std::vector<double> p;
    for (int i = 0; i < 800; ++i)
      for (const double c : {-0.3, 0.2, -0.1}) p.push_back(c + rng.uniform(-side, side));
    const Pairs expected = bruteForce(p, 0.06);
    EXPECT_FALSE(expected.empty()) << side;
    EXPECT_EQ(hashed(hash, p, 0.06), expected) << side;
  }
}

TEST(SpatialHash, GridPointsAtTheRadiusAreApartAndFarPointsAreFound) {
  std::vector<double> p;
  for (int i = 0; i < 6; ++i)  // a row 1 apart: none closer than radius 1
    for (const double c : {static_cast<double>(i) - 2.0, 0.0, 0.0}) p.push_back(c);
  SpatialHash hash;
  EXPECT_TRUE(hashed(hash, p, 1.0).empty());
  EXPECT_EQ(hashed(hash, p, 1.0001).size(), 5u);
  for (const double x : {-1e9, -1e9 + 0.9})  // far out: cells clamped on y and z
    for (const double c : {x, 3e9, -2e9}) p.push_back(c);
  EXPECT_EQ(hashed(hash, p, 1.0), (Pairs{{6, 7}}));
  EXPECT_EQ(hashed(hash, p, 1.0001), bruteForce(p, 1.0001));
}

TEST(SpatialHash, SpheresOfDifferentRadiiAreFoundOnceEach) {
  Pcg32 rng(11);
  SpatialHash hash;
  for (const double spread : {0.0, 0.5, 3.0}) {  // radii 0.02 .. 0.02 (1 + spread), skewed
    std::vector<double> p, r;
    for (int i = 0; i < 1000; ++i) {
      for (int k = 0; k < 3; ++k) p.push_back(rng.uniform(-0.5, 0.5));
      const double u = rng.uniform(0.0, 1.0);
      r.push_back(0.02 * (1.0 + spread * u * u * u));
    }
    const Pairs expected = bruteForce(p, r);
    EXPECT_GT(expected.size(), 100u) << spread;
    EXPECT_EQ(hashed(hash, p, r), expected) << spread;
  }
  // One sphere larger than the cloud (tested against every other one) and ties in radius.
  std::vector<double> p, r;
  for (int i = 0; i < 300; ++i) {
    for (int k = 0; k < 3; ++k) p.push_back(rng.uniform(-0.2, 0.2));
    r.push_back(i % 7 == 0 ? 0.05 : 0.01);
  }
  r[17] = 10.0;
  EXPECT_EQ(hashed(hash, p, r), bruteForce(p, r));
}

TEST(SpatialHash, SpheresOfDifferentRadiiOnAFoldedSheetUseDenseCells) {
  // A sheet of 40 × 40 points 1 cm apart folded over onto itself 1.5 cm above (as a cloth's
  // halfway points): its bounding box holds few cells per point, so the cells are a dense
  // grid, walked in rows; radii from 0.75 cm up to 4× that, some sharing a radius.
  Pcg32 rng(3);
  std::vector<double> p, r;
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j) {
      const bool upper = j >= 20;
      const double x = 0.01 * i, y = upper ? 0.015 : 0.0, z = 0.01 * (upper ? 39 - j : j);
      for (const double c : {x, y, z}) p.push_back(c + rng.uniform(-0.002, 0.002));
      const double u = rng.uniform(0.0, 1.0);
      r.push_back(i % 9 == 0 ? 0.0075 : 0.0075 * (1.0 + 3.0 * u * u * u * u));
    }
  const Pairs expected = bruteForce(p, r);
  EXPECT_GT(expected.size(), 4000u);
  SpatialHash hash;
  EXPECT_EQ(hashed(hash, p, r), expected);
}

TEST(SpatialHash, PointsSpreadFarApartUseHashedCells) {
  // 400 points in small clusters 1000 cells apart: the bounding box holds far more cells
  // than kDenseCells per point, so the cells are hashed; the pairs are the same.
  Pcg32 rng(5);
  std::vector<double> p;
  for (int c = 0; c < 40; ++c)
    for (int i = 0; i < 10; ++i)
      for (const double centre : {100.0 * c, -50.0 * (c % 3), 30.0 * (c % 5)})
        p.push_back(centre + rng.uniform(-0.1, 0.1));
  const Pairs expected = bruteForce(p, 0.05);
  EXPECT_FALSE(expected.empty());
  SpatialHash hash;
  EXPECT_EQ(hashed(hash, p, 0.05), expected);
}
