// test_stability_constraints.cpp — the hard case of constrained particles (sim/constraints.h):
// a chain of 40 rods hanging from a pivot, released horizontally, its last bead 1000 times
// heavier than the others. J W Jᵀ then has rows whose diagonals differ by 1000 (conditioning
// CG must survive), and the light links whip round the heavy end.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "scene/scene_spec.h"
#include "scene/world_builder.h"
#include "sim/constraints.h"
#include "sim/world.h"
#include "test_helpers.h"

using namespace partsim;

namespace {

constexpr int kRods = 40;
constexpr double kLink = 0.05;  // m

// kRods rods: a pivot at (0, 2, 0) holds bead 0, rods join beads k and k + 1; beads of 10 g,
// the last one 10 kg, all on the horizontal line y = 2 at rest.
std::string chainScene(const std::string& integrator, double dt, const std::string& method) {
  std::ostringstream s;
  s << testutil::kHead << "[solver]\nintegrator = \"" << integrator << "\"\ndt = " << dt
    << "\n[[force]]\ntype = \"gravity\"\n[constraints]\nmethod = \"" << method << "\"\n";
  for (int k = 0; k < kRods; ++k)
    s << "[[particle]]\nposition = [" << kLink * (k + 1)
      << ", 2.0, 0.0]\nmass = " << (k + 1 == kRods ? 10.0 : 0.01) << "\n";
  s << "[[constraint]]\ntype = \"pivot\"\na = 0\npoint = [0.0, 2.0, 0.0]\n";
  for (int k = 0; k + 1 < kRods; ++k)
    s << "[[constraint]]\ntype = \"rod\"\na = " << k << "\nb = " << k + 1 << "\n";
  return s.str();
}

// The largest relative rod-length error over `seconds`; -1 if a position became non-finite.
double worstRod(World& w, double seconds, double h) {
  const auto& x = w.particles.x;
  double worst = 0.0;
  for (long long step = 0; step < std::llround(seconds / h); ++step) {
    w.step(h);
    for (int k = 0; k < kRods; ++k) {
      const double* p = &x[3 * static_cast<std::size_t>(k)];
      const double q[3] = {0.0, 2.0, 0.0};
      const double* prev = k == 0 ? q : p - 3;
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) return -1.0;
      const double len = std::hypot(p[0] - prev[0], p[1] - prev[1], p[2] - prev[2]);
      worst = std::max(worst, std::abs(len - kLink) / kLink);
    }
  }
  return worst;
}

}  // namespace

// rk4 at 2.5e-4 s (at 1e-3 s the light links' transverse motion between taut rods, ω ≈ √(2T /
// (m L)) ≈ 1100 rad/s under the heavy bead's pull, leaves rk4's stability region as the whip
// forms, at 2.6 s; docs/notes-sim.md#constraints).
TEST(StabilityConstraints, HeavyBeadChainKeepsEveryRodUnderLagrange) {
  const double h = 2.5e-4;
  auto w = testutil::worldOf(chainScene("rk4", h, "lagrange"));
  const double worst = worstRod(*w, 4.0, h);
  ASSERT_GE(worst, 0.0) << "a position became non-finite";
  EXPECT_LT(worst, 1e-3);
  EXPECT_LT(w->particles.x[3 * (kRods - 1) + 1], 2.0 - 0.5);  // the heavy end fell
}
