// test_galton.cpp — scenes/galton.toml as a statistics experiment: balls dropped onto the top
// peg of a triangular lattice of ROWS rows go left or right at each row, so the bin a ball
// ends in is Binomial(ROWS, 1/2) distributed (the Galton board, or quincunx). The shipped
// scene, simulated to its end with its seed, must give bin counts that a chi-square
// goodness-of-fit test does not reject at the 1 % level. The expected counts come from the
// binomial law, not from a run of the code; a simulation whose balls pass through pegs, stick
// to them, or fly over several pegs (a flat or bimodal histogram) fails it.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <vector>

#include "scene/scene_spec.h"
#include "scene/world_builder.h"
#include "sim/world.h"
#include "test_helpers.h"

namespace {

using namespace partsim;
using testutil::scenePath;

constexpr int kRows = 8;            // scripts/make-galton.py: ROWS
constexpr double kBinWidth = 0.05;  // D: the bins are D wide, centred on x = (k - ROWS/2) D
constexpr double kBinHeight = 0.9;  // BIN_H: a ball below it is in a bin

// Bin index of a ball at x (0 .. kRows), or -1 outside the board.
int binOf(double x) {
  const int k = static_cast<int>(std::floor(x / kBinWidth + (kRows + 1) / 2.0));
  return k >= 0 && k <= kRows ? k : -1;
}

TEST(Galton, BinCountsFollowTheBinomialDistribution) {
  const SceneSpec spec = parseScene(scenePath("galton"));
  std::unique_ptr<World> w = buildWorld(spec);
  w->advanceTo(spec.duration);

  std::vector<int> counts(kRows + 1, 0);
  int inBins = 0;
  const ParticleSystem& ps = w->particles;
  for (std::size_t i = 0; i < ps.count(); ++i) {
    const int k = binOf(ps.x[3 * i]);
    if (k < 0 || ps.x[3 * i + 1] > kBinHeight) continue;
    ++counts[static_cast<std::size_t>(k)];
    ++inBins;
  }
  // Every ball has landed (allowing for two still on their way down).
  ASSERT_GE(ps.count(), 100u);
  EXPECT_GE(inBins, 98) << "balls left above the bins";

  // Chi-square with the outer bins pooled so that every category expects at least 5 balls:
  // {0, 1, 2}, 3, 4, 5, {6, 7, 8}; 5 categories, 4 degrees of freedom, whose 1 % critical
  // value is 13.28.
  const std::vector<std::vector<int>> categories = {{0, 1, 2}, {3}, {4}, {5}, {6, 7, 8}};
  double chi2 = 0.0;
  std::ostringstream table;
  for (const auto& cat : categories) {
    double p = 0.0;
    int observed = 0;
    for (int k : cat) {
      p += std::tgamma(kRows + 1.0) / (std::tgamma(k + 1.0) * std::tgamma(kRows - k + 1.0)) /
           std::pow(2.0, kRows);
      observed += counts[static_cast<std::size_t>(k)];
    }
    const double expected = p * inBins;
    ASSERT_GE(expected, 5.0);
    chi2 += (observed - expected) * (observed - expected) / expected;
    table << " " << observed << "/" << expected;
  }
  EXPECT_LT(chi2, 13.28) << "observed/expected per category:" << table.str();
  // Both halves are used: a board that sends every ball one way fails here too.
  EXPECT_GT(counts[3] + counts[2], 10);
  EXPECT_GT(counts[5] + counts[6], 10);
}

}  // namespace
