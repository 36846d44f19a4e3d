// test_spatial_hash.cpp — the broadphase of cloth self-collision (sim/spatial_hash.h).
// Invariant: findPairs lists exactly the pairs of points closer than the radius that a
// brute-force test of every pair finds, each once with a < b, the same twice — for
// random points of several densities, for points on a grid at exactly the radius (not
// closer: left out), far from the origin beyond the clamped cells and at negative coordinates.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "sim/random.h"
#include "sim/spatial_hash.h"

using namespace partsim;

namespace {

using Pairs = std::vector<std::pair<std::uint32_t, std::uint32_t>>;

Pairs bruteForce(const std::vector<double>& p, double radius) {
  Pairs out;
  const auto n = static_cast<std::uint32_t>(p.size() / 3);
  for (std::uint32_t a = 0; a < n; ++a)
    for (std::uint32_t b = a + 1; b < n; ++b) {
      const double d[3] = {p[3 * b] - p[3 * a], p[3 * b + 1] - p[3 * a + 1],
                           p[3 * b + 2] - p[3 * a + 2]};
      if (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < radius * radius) out.emplace_back(a, b);
    }
  return out;
}

// The hash's pairs, sorted (after checking a < b, none twice, and the same on a second call).
Pairs hashed(SpatialHash& hash, const std::vector<double>& p, double radius) {
  std::vector<SpatialHash::Pair> found;
  hash.findPairs(p.data(), p.size() / 3, radius, found);
  Pairs out, again;
  for (const auto& q : found) {
    EXPECT_LT(q.a, q.b);
    out.emplace_back(q.a, q.b);
  }
  hash.findPairs(p.data(), p.size() / 3, radius, found);
  for (const auto& q : found) again.emplace_back(q.a, q.b);
  EXPECT_EQ(again, out);  // the same order every time
  std::sort(out.begin(), out.end());
  EXPECT_EQ(std::adjacent_find(out.begin(), out.end()), out.end()) << "a pair found twice";
  return out;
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
