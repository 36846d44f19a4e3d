// test_constraints.cpp — constrained particles (sim/constraints.h; Witkin & Baraff,
// "Constrained Dynamics"): the pendulum's period against the closed form 4√(L/g) K(sin θ₀/2),
// the rod's tension against m g and m g + m v²/L, the double pendulum's energy and rod lengths,
// a bead on a vertical wire, drift with and without feedback, projection, and the scene keys'
// validation ([[constraint]], [constraints], [[rope]]).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <sstream>

#include "scene/scene_spec.h"
#include "scene/world_builder.h"
#include "sim/constraints.h"
#include "sim/world.h"
#include "test_helpers.h"

using namespace partsim;
using testutil::docSection;
using testutil::errorOf;
using testutil::kHead;
using testutil::worldOf;

namespace {

constexpr double kG = 9.81;

// The complete elliptic integral of the first kind, K(k) = π / (2 AGM(1, √(1 − k²))).
double ellipticK(double k) {
  double a = 1.0, b = std::sqrt(1.0 - k * k);
  for (int i = 0; i < 40; ++i) {
    const double an = 0.5 * (a + b);
    b = std::sqrt(a * b);
    a = an;
  }
  return std::numbers::pi / (2.0 * a);
}

std::string solver(const std::string& integrator, double dt) {
  std::ostringstream s;
  s.precision(17);
  s << "[solver]\nintegrator = \"" << integrator << "\"\ndt = " << dt << "\n";
  return s.str();
}

const std::string kGravity = "[[force]]\ntype = \"gravity\"\n";

// A pendulum of length 1 hung from (0, 2, 0), released at rest from 90° (horizontal).
std::string pendulumScene(const std::string& integrator, double dt, const std::string& extra = "") {
  return kHead + solver(integrator, dt) + kGravity +
         "[[particle]]\nposition = [1.0, 2.0, 0.0]\nmass = 1.0\n"
         "[[constraint]]\ntype = \"pivot\"\na = 0\npoint = [0.0, 2.0, 0.0]\n" +
         extra;
}

// Two rods of length 1 from (0, 2, 0), both horizontal at the start: the double pendulum.
std::string doublePendulumScene(const std::string& integrator, double dt,
                                const std::string& extra = "") {
  return kHead + solver(integrator, dt) + kGravity +
         "[[particle]]\nposition = [1.0, 2.0, 0.0]\nmass = 1.0\n"
         "[[particle]]\nposition = [2.0, 2.0, 0.0]\nmass = 1.0\n"
         "[[constraint]]\ntype = \"pivot\"\na = 0\npoint = [0.0, 2.0, 0.0]\n"
         "[[constraint]]\ntype = \"rod\"\na = 0\nb = 1\n" +
         extra;
}

double dist(const World& w, std::size_t i, const double* p) {
  const double* x = &w.particles.x[3 * i];
  return std::hypot(x[0] - p[0], x[1] - p[1], x[2] - p[2]);
}

// The largest relative rod-length error of the double pendulum over `seconds`, and its
// energy's largest excursion.
struct Errors {
  double maxLengthError = 0.0, maxEnergyError = 0.0;
};
Errors runDoublePendulum(World& w, double seconds, double h) {
  Errors r;
  const double e0 = w.energy();
  const double anchor[3] = {0.0, 2.0, 0.0};
  const auto steps = static_cast<long long>(std::llround(seconds / h));
  for (long long s = 0; s < steps; ++s) {
    w.step(h);
    const double* x1 = &w.particles.x[3];
    r.maxLengthError = std::max(
        {r.maxLengthError, std::abs(dist(w, 0, anchor) - 1.0), std::abs(dist(w, 0, x1) - 1.0)});
    r.maxEnergyError = std::max(r.maxEnergyError, std::abs(w.energy() - e0));
  }
  return r;
}

}  // namespace

// T = 4 √(L/g) K(sin 45°) = 2.367842 s for L = 1, g = 9.81, measured between the first and
// the third crossing of x = 0 (the bottom, where x'' = 0, so linear interpolation of the
// crossing time is accurate to O(h³)).
TEST(Constraints, PendulumFrom90DegreesHasTheClosedFormPeriod) {
  const double h = 1e-4;
  auto w = worldOf(pendulumScene("rk4", h));
  const double period = 4.0 * std::sqrt(1.0 / kG) * ellipticK(std::sin(std::numbers::pi / 4));
  ASSERT_NEAR(period, 2.367842, 1e-6);
  const double anchor[3] = {0.0, 2.0, 0.0};
  std::vector<double> crossings;
  double worst = 0.0;
  double xPrev = w->particles.x[0];
  for (int s = 0; s < 40000 && crossings.size() < 3; ++s) {
    const double t0 = w->particles.t;
    w->step(h);
    const double x = w->particles.x[0];
    if ((xPrev > 0.0) != (x > 0.0)) crossings.push_back(t0 + h * xPrev / (xPrev - x));
    xPrev = x;
    worst = std::max(worst, std::abs(dist(*w, 0, anchor) - 1.0));
  }
  ASSERT_EQ(crossings.size(), 3u);
  EXPECT_NEAR(crossings[2] - crossings[0], period, 1e-4);
  EXPECT_LT(worst, 1e-6);
}

// Hanging at rest the rod holds m g; at the bottom of a swing at speed v it holds
// m g + m v²/L (the centripetal force on top of the weight).
TEST(Constraints, TensionIsTheWeightAtRestAndAddsMv2OverLAtTheBottom) {
  const double m = 2.0, L = 0.75;
  std::ostringstream scene;
  scene << kHead << kGravity << "[[particle]]\nposition = [0.0, " << 2.0 - L
        << ", 0.0]\nmass = " << m
        << "\n[[constraint]]\ntype = \"pivot\"\na = 0\npoint = [0.0, 2.0, 0.0]\n";
  auto w = worldOf(scene.str());
  std::vector<double> d(w->particles.dim());
  w->particles.derivEval(d.data());
  ASSERT_EQ(w->particles.constraints()->multipliers().size(), 1u);
  EXPECT_NEAR(-w->particles.constraints()->multipliers()[0], m * kG, 1e-9 * m * kG);
  EXPECT_NEAR(d[4], 0.0, 1e-9);  // it does not move: the rod cancels gravity
  for (double v : {0.5, 3.0}) {
    w->particles.v[0] = v;
    w->particles.derivEval(d.data());
    const double expected = m * kG + m * v * v / L;
    EXPECT_NEAR(-w->particles.constraints()->multipliers()[0], expected, 1e-9 * expected) << v;
    EXPECT_NEAR(d[4], v * v / L, 1e-9 * v * v / L) << v;  // centripetal acceleration
  }
}

// The swing released from 90° reaches the bottom with v² = 2 g L: tension 3 m g there.
TEST(Constraints, TensionAtTheBottomOfTheSwingFrom90DegreesIsThreeTimesTheWeight) {
  const double h = 1e-4;
  auto w = worldOf(pendulumScene("rk4", h));
  std::vector<double> d(w->particles.dim());
  double xPrev = w->particles.x[0];
  for (int s = 0; s < 10000; ++s) {
    w->step(h);
    if (xPrev > 0.0 && w->particles.x[0] <= 0.0) break;
    xPrev = w->particles.x[0];
  }
  w->particles.derivEval(d.data());
  // Within one step of the bottom: the angle is at most v h / L = 4.4e-4 rad away.
  EXPECT_NEAR(-w->particles.constraints()->multipliers()[0], 3.0 * kG, 1e-5 * kG);
}

TEST(Constraints, DoublePendulumKeepsItsEnergyAndRodLengths) {
  const double h = 2e-4;
  auto w = worldOf(doublePendulumScene("rk4", h));
  const Errors r = runDoublePendulum(*w, 10.0, h);
  EXPECT_LT(r.maxEnergyError, 1.5e-4);
  EXPECT_LT(r.maxLengthError, 1e-6);
  // It moved: the lower bob is not where it started (a solver that froze it would pass above).
  EXPECT_GT(std::abs(w->particles.x[3] - 2.0), 0.1);
}

// A bead on a vertical circle of radius 0.8 released at 90° from the bottom: on the wire within
// 1e-6 m, its energy within 1e-5 of m g R.
TEST(Constraints, BeadOnAVerticalWireStaysOnItAndKeepsItsEnergy) {
  const double h = 1e-3, R = 0.8;
  auto w = worldOf(kHead + solver("rk4", h) + kGravity +
                   "[[particle]]\nposition = [0.8, 1.0, 0.0]\nvelocity = [0.0, 0.0, 0.5]\n"
                   "[[constraint]]\ntype = \"wire\"\na = 0\ncenter = [0.0, 1.0, 0.0]\n"
                   "normal = [0.0, 0.0, 1.0]\nradius = 0.8\n");
  // The initial velocity out of the wire's plane was projected away at build.
  EXPECT_EQ(w->particles.v[2], 0.0);
  const double e0 = w->energy();
  const double c[3] = {0.0, 1.0, 0.0};
  double off = 0.0, de = 0.0, lowest = 1.0;
  for (int s = 0; s < 10000; ++s) {
    w->step(h);
    off = std::max({off, std::abs(dist(*w, 0, c) - R), std::abs(w->particles.x[2])});
    de = std::max(de, std::abs(w->energy() - e0));
    lowest = std::min(lowest, w->particles.x[1]);
  }
  EXPECT_LT(off, 1e-6);
  EXPECT_LT(de, 1e-5 * kG * R);
  EXPECT_LT(lowest, 1.0 - R + 1e-3);  // it swung through the bottom
}

// Drift: under symplectic Euler the pendulum's |C| grows without feedback (ks = kd = 0): the
// step leaves it off by about h² v² / (2L) each time, and nothing brings it back. With the
// default feedback (ks = 100, kd = 20) it stays near the balance of that drift, a rate of
// h v² / (2L), and the feedback: ks C = kd h v² / (2L).
TEST(Constraints, WithoutFeedbackTheDriftGrowsWithItItStaysBounded) {
  const double h = 1e-3;
  auto loose = worldOf(pendulumScene("symplectic-euler", h, "[constraints]\nks = 0\nkd = 0\n"));
  auto held = worldOf(pendulumScene("symplectic-euler", h));
  std::vector<double> l, k;  // the largest |C| in each 25 s of 100 s
  for (int window = 0; window < 4; ++window) {
    double a = 0.0, b = 0.0;
    for (int i = 0; i < 25000; ++i) {
      loose->step(h);
      held->step(h);
      a = std::max(a, loose->particles.constraints()->violation(loose->particles));
      b = std::max(b, held->particles.constraints()->violation(held->particles));
    }
    l.push_back(a);
    k.push_back(b);
  }
  EXPECT_GT(l[3], 2.5 * l[0]);  // grows, about linearly
  EXPECT_GT(l[1], l[0]);
  EXPECT_GT(l[2], l[1]);
  EXPECT_LT(k[3], 1.5 * k[0]);  // bounded
  EXPECT_LT(k[3], 0.02 * l[3]);
  EXPECT_LT(k[3], 2.0 * 20.0 * h * 2.0 * kG / (2.0 * 100.0));  // twice that, v² <= 2 g L
}

// Projection under symplectic Euler: positions and velocities back on the constraints after
// every step, to the tolerance.
TEST(Constraints, ProjectionKeepsTheDoublePendulumOnItsRods) {
  const double h = 1e-3;
  auto w = worldOf(
      doublePendulumScene("symplectic-euler", h, "[constraints]\nmethod = \"projection\"\n"));
  const Errors r = runDoublePendulum(*w, 10.0, h);
  EXPECT_LT(r.maxLengthError, 1e-9);
  EXPECT_GT(std::abs(w->particles.x[3] - 2.0), 0.1);  // it moved
  EXPECT_LT(w->particles.constraints()->velocityViolation(w->particles), 1e-9);
}

// Without [[constraint]] no constraint object exists (no code runs, nothing allocated), and
// a scene with them is no longer stepped block by block.
TEST(Constraints, OnlyScenesThatDeclareConstraintsHaveThem) {
  auto plain = worldOf(kHead + kGravity + "[[particle]]\n[constraints]\nmethod = \"projection\"\n");
  EXPECT_EQ(plain->particles.constraints(), nullptr);
  EXPECT_TRUE(plain->particles.separable());
  auto w = worldOf(pendulumScene("symplectic-euler", 1e-3));
  ASSERT_NE(w->particles.constraints(), nullptr);
  EXPECT_FALSE(w->particles.separable());
  EXPECT_EQ(w->particles.constraints()->method(), ConstraintMethod::Lagrange);
}

TEST(ConstraintScene, DefaultLengthsAreTheInitialDistances) {
  const SceneSpec s = parseSceneText(
      kHead +
          "[[particle]]\nposition = [0.0, 0.0, 0.0]\n[[particle]]\nposition = [3.0, 4.0, 0.0]\n"
          "[[constraint]]\ntype = \"rod\"\na = 0\nb = 1\n"
          "[[constraint]]\ntype = \"pivot\"\na = 1\npoint = [3.0, 0.0, 0.0]\n"
          "[[constraint]]\ntype = \"wire\"\na = 0\ncenter = [0.0, 2.0, 0.0]\n"
          "normal = [0.0, 0.0, 2.0]\n",
      "ok.toml");
  ASSERT_EQ(s.constraints.defs.size(), 3u);
  EXPECT_DOUBLE_EQ(s.constraints.defs[0].length, 5.0);
  EXPECT_DOUBLE_EQ(s.constraints.defs[1].length, 4.0);
  EXPECT_DOUBLE_EQ(s.constraints.defs[2].length, 2.0);
  EXPECT_DOUBLE_EQ(s.constraints.defs[2].normal[2], 1.0);  // normalised
}

TEST(ConstraintScene, BadConstraintsNameFileLineAndColumn) {
  const std::string two = kHead +
                          "[[particle]]\nposition = [1.0, 0.0, 0.0]\n"
                          "[[particle]]\nposition = [0.0, 0.0, 0.0]\npinned = true\n";
  EXPECT_EQ(errorOf(two + "[[constraint]]\ntype = \"rod\"\na = 0\nb = 1\n"),
            "bad.toml:11:5: [[constraint]] b: particle 1 is pinned: a constraint on it would have "
            "nothing to move (use a \"pivot\" with `point` at its position to hang a particle "
            "from a fixed point)");
  EXPECT_EQ(errorOf(two + "[[constraint]]\ntype = \"rod\"\na = 0\nb = 0\n"),
            "bad.toml:8:1: [[constraint]]: a rod needs two different particles ('a' equals 'b')");
  EXPECT_EQ(errorOf(two + "[[constraint]]\ntype = \"pivot\"\na = 0\npoint = [1.0, 0.0, 0.0]\n"),
            "bad.toml:8:1: [[constraint]]: the particles start at distance 0, so the default "
            "'length' (the initial distance) would be 0; give a length > 0");
  EXPECT_EQ(errorOf(two + "[[constraint]]\ntype = \"pivot\"\na = 0\nlength = 0.0\n"),
            "bad.toml:11:10: [[constraint]] length: expected a length in metres, > 0, got 0");
  EXPECT_EQ(errorOf(two + "[[constraint]]\ntype = \"wire\"\na = 0\nnormal = [0, 0, 0]\n"),
            "bad.toml:11:10: [[constraint]] normal: expected a non-zero direction, got a "
            "zero-length vector");
  EXPECT_EQ(errorOf(two + "[[constraint]]\ntype = \"wire\"\na = 0\n"
                          "[[constraint]]\ntype = \"wire\"\na = 0\ncenter = [0.0, 1.0, 0.0]\n"),
            "bad.toml:13:5: [[constraint]] a: particle 0 is already on a wire: a bead can be on "
            "one wire only (two circles meet in at most two points)");
  EXPECT_EQ(errorOf(two + "[[constraint]]\ntype = \"rod\"\na = 0\nb = 2\n"),
            "bad.toml:11:5: [[constraint]] b: expected an index of a [[particle]], 0 to 2 - 1, "
            "got the integer 2");
  EXPECT_EQ(errorOf(two + "[[constraint]]\ntype = \"pivot\"\na = 0\nb = 1\n").substr(0, 40),
            "bad.toml:11:1: [[constraint]] b: unknown");
}

// Lagrange multipliers live in derivEval, which implicit Euler does not call: a clear error
// at the integrator (in [solver], [compare] or --integrator); projection works with it.
TEST(ConstraintScene, ImplicitEulerWithLagrangeIsAClearError) {
  const std::string scene = pendulumScene("implicit-euler", 1e-3);
  const std::string e = errorOf(scene);
  EXPECT_EQ(e.substr(0, 34), "bad.toml:4:14: [solver] integrator");
  EXPECT_CONTAINS(e,
                  "cannot keep lagrange constraints (the first [[constraint]] or [[rope]] of "
                  "rods is at line 11)");
  EXPECT_CONTAINS(errorOf(pendulumScene("rk4", 1e-3) +
                          "[compare]\nintegrators = [\"rk4\", \"implicit-euler\"]\n"),
                  "[compare]: integrator \"implicit-euler\" cannot keep lagrange constraints");
  SceneSpec s = parseSceneText(pendulumScene("rk4", 1e-3), "ok.toml");
  s.integrator = "implicit-euler";
  EXPECT_THROW(validateOverrides(s), InputError);
  auto w =
      worldOf(pendulumScene("implicit-euler", 1e-3, "[constraints]\nmethod = \"projection\"\n"));
  const double anchor[3] = {0.0, 2.0, 0.0};
  double lowest = 2.0, off = 0.0;
  for (int i = 0; i < 1000; ++i) {
    w->step(1e-3);
    lowest = std::min(lowest, w->particles.x[1]);
    off = std::max(off, std::abs(dist(*w, 0, anchor) - 1.0));
  }
  EXPECT_LT(off, 1e-9);
  EXPECT_LT(lowest, 1.01);  // it swung through the bottom
}

// [[rope]]: count particles evenly from start to end; rods between neighbours (a pivot where a
// neighbour is pinned), or springs; end_mass on the last particle.
TEST(ConstraintScene, RopeIsParticlesJoinedByRodsOrSprings) {
  const SceneSpec s = parseSceneText(
      kHead +
          "[[particle]]\nposition = [5.0, 0.0, 0.0]\n"
          "[[rope]]\nstart = [0.0, 2.0, 0.0]\nend = [1.0, 2.0, 0.0]\ncount = 5\nmass = 0.1\n"
          "end_mass = 2.0\npin_start = true\n"
          "[[rope]]\nstart = [0.0, 0.0, 0.0]\nend = [0.0, 0.0, 3.0]\ncount = 4\nlink = \"spring\"\n"
          "ks = 50\n",
      "ok.toml");
  ASSERT_EQ(s.particles.size(), 1u + 5u + 4u);
  EXPECT_TRUE(s.particles[1].pinned);
  EXPECT_FALSE(s.particles[5].pinned);
  EXPECT_DOUBLE_EQ(s.particles[3].x[0], 0.5);
  EXPECT_DOUBLE_EQ(s.particles[5].mass, 2.0);
  EXPECT_DOUBLE_EQ(s.particles[4].mass, 0.1);
  ASSERT_EQ(s.constraints.defs.size(), 4u);
  EXPECT_EQ(s.constraints.defs[0].type, ConstraintType::Pivot);  // to the pinned start
  EXPECT_EQ(s.constraints.defs[0].a, 2u);
  EXPECT_DOUBLE_EQ(s.constraints.defs[0].point[1], 2.0);
  for (std::size_t k = 1; k < 4; ++k) {
    EXPECT_EQ(s.constraints.defs[k].type, ConstraintType::Rod);
    EXPECT_EQ(s.constraints.defs[k].a, 1 + k);
    EXPECT_EQ(s.constraints.defs[k].b, 2 + k);
    EXPECT_DOUBLE_EQ(s.constraints.defs[k].length, 0.25);
  }
  ASSERT_EQ(s.springs.size(), 3u);
  EXPECT_EQ(s.springs[0].a, 6u);
  EXPECT_EQ(s.springs[2].b, 9u);
  EXPECT_DOUBLE_EQ(s.springs[1].ks, 50.0);
  EXPECT_CONTAINS(errorOf(kHead + "[[rope]]\nstart = [1.0, 1.0, 1.0]\nend = [1.0, 1.0, 1.0]\n"),
                  "bad.toml:3:1: [[rope]]: 'start' and 'end' are the same point");
  EXPECT_CONTAINS(errorOf(kHead + "[[rope]]\ncount = 1\n"), "bad.toml:4:9: [[rope]] count:");
}

// A rope of rods pinned at its start, released horizontally, hangs straight down in the end
// (drag takes its energy): its free end at start − (length) ŷ.
TEST(Constraints, PinnedRopeOfRodsHangsStraightDown) {
  auto w = worldOf(kHead + solver("rk4", 2e-3) + kGravity +
                   "[[force]]\ntype = \"drag\"\nk = 0.05\n"
                   "[[rope]]\nstart = [0.0, 2.0, 0.0]\nend = [1.0, 2.0, 0.0]\ncount = 11\n"
                   "mass = 0.1\npin_start = true\n");
  for (int i = 0; i < 15000; ++i) w->step(2e-3);
  const double* end = &w->particles.x[3 * 10];
  EXPECT_NEAR(end[0], 0.0, 1e-3);
  EXPECT_NEAR(end[1], 1.0, 1e-3);
  EXPECT_LT(w->particles.constraints()->violation(w->particles), 1e-6);
}

// The frame draws each constraint as an opaque line: a rod between its particles, a pivot from
// its point, a wire as a closed circle of its radius in its plane; show = false draws none.
TEST(Constraints, ConstraintsAreDrawnAsOpaqueLines) {
  const std::string scene = kHead +
                            "[[particle]]\nposition = [1.0, 2.0, 0.0]\n"
                            "[[particle]]\nposition = [2.0, 2.0, 0.0]\n"
                            "[[particle]]\nposition = [0.0, 0.5, 0.0]\n"
                            "[[constraint]]\ntype = \"pivot\"\na = 0\npoint = [0.0, 2.0, 0.0]\n"
                            "[[constraint]]\ntype = \"rod\"\na = 0\nb = 1\n"
                            "[[constraint]]\ntype = \"wire\"\na = 2\ncenter = [0.0, 1.0, 0.0]\n"
                            "normal = [0.0, 1.0, 0.0]\n";
  auto w = worldOf(scene);
  Frame f;
  w->fillFrame(f);
  ASSERT_EQ(f.trails.size(), 1u);
  const TrailDraw& t = f.trails[0];
  EXPECT_FALSE(t.fade);
  ASSERT_EQ(t.offsets.size(), 4u);
  EXPECT_EQ(t.offsets[1], 2u);  // pivot: point, then particle 0
  EXPECT_EQ(t.offsets[2], 4u);  // rod: particle 1, then particle 0
  EXPECT_FLOAT_EQ(t.points[0], 0.0f);
  EXPECT_FLOAT_EQ(t.points[3], 1.0f);
  EXPECT_FLOAT_EQ(t.points[6], 2.0f);
  for (std::uint32_t i = t.offsets[2]; i < t.offsets[3]; ++i) {  // the wire: radius 0.5 at y = 1
    const float* p = &t.points[3 * i];
    EXPECT_NEAR(std::hypot(p[0], p[2]), 0.5f, 1e-6f);
    EXPECT_NEAR(p[1], 1.0f, 1e-6f);
  }
  for (std::uint32_t k = 0; k < 3; ++k)  // closed
    EXPECT_NEAR(t.points[3 * t.offsets[2] + k], t.points[3 * (t.offsets[3] - 1) + k], 1e-6f);
  auto hidden = worldOf(scene + "[constraints]\nshow = false\n");
  hidden->fillFrame(f);
  EXPECT_TRUE(f.trails.empty());
}

// The run summary: per declared type its count and the largest |C| and |Ċ| over the run (as
// Constraints::stats records them after every step), then the solver's iterations.
TEST(Constraints, RunSummaryListsEachTypesLargestViolationAndTheIterations) {
  auto w = worldOf(doublePendulumScene("rk4", 1e-3));
  double worstRod = 0.0;
  for (int i = 0; i < 500; ++i) {
    w->step(1e-3);
    worstRod = std::max(worstRod, w->particles.constraints()->violation(w->particles, 0));
  }
  const Constraints& c = *w->particles.constraints();
  EXPECT_EQ(c.stats()[0].count, 1u);  // rod
  EXPECT_EQ(c.stats()[1].count, 1u);  // pivot
  EXPECT_EQ(c.stats()[2].count, 0u);  // wire
  EXPECT_EQ(c.stats()[0].maxC, worstRod);
  EXPECT_GT(c.stats()[0].maxCdot, 0.0);
  EXPECT_EQ(c.solves(), 4 * 500);    // rk4: four derivEvals per step, one solve each
  EXPECT_LE(c.mostIterations(), 2);  // two rows: CG is exact in two iterations
  const auto lines = c.summaryLines();
  ASSERT_EQ(lines.size(), 3u);  // rod, pivot (no wire), then the solver
  EXPECT_EQ(lines[0].rfind("rod x1: max |C| ", 0), 0u) << lines[0];
  EXPECT_EQ(lines[1].rfind("pivot x1: max |C| ", 0), 0u) << lines[1];
  EXPECT_EQ(lines[2], "lagrange (direct): 2000 solves, linear time (a forest)");
  const testutil::CliResult r =
      testutil::run("simulate -q --duration 0.5 " + testutil::scenePath("pendulum"));
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_CONTAINS(r.out, "constraints rod x1: max |C| ");
  EXPECT_CONTAINS(r.out, "constraints pivot x2: max |C| ");
  EXPECT_CONTAINS(r.out, "constraints lagrange (direct): ");
  auto cg = worldOf(doublePendulumScene("rk4", 1e-3, "[constraints]\nsolver = \"cg\"\n"));
  for (int i = 0; i < 10; ++i) cg->step(1e-3);
  EXPECT_EQ(cg->particles.constraints()->summaryLines()[2].rfind("lagrange (CG): 40 solves, ", 0),
            0u);
}

// Every key the three tables read is documented in their sections, and a table giving all of
// them parses (none is refused as unknown).
TEST(ConstraintScene, EveryKeyIsDocumentedAndAccepted) {
  const std::string constraint = docSection("## `[[constraint]]`");
  const std::string settings = docSection("## `[constraints]`");
  const std::string rope = docSection("## `[[rope]]`");
  for (const char* key : {"a", "b", "length", "point", "center", "normal", "radius"})
    EXPECT_CONTAINS(constraint, std::string("`") + key);
  for (const char* key : {"method", "ks", "kd", "tolerance", "max_iterations", "show", "solver"})
    EXPECT_CONTAINS(settings, std::string("| `") + key + "`");
  for (const char* key : {"start", "end", "count", "mass", "end_mass", "radius", "color", "link",
                          "ks", "kd", "pin_start", "pin_end"})
    EXPECT_CONTAINS(rope, std::string("`") + key + "`");
  for (const char* type : {"rod", "pivot", "wire"})
    EXPECT_CONTAINS(constraint, std::string("| `\"") + type + "\"` |");
  const SceneSpec s = parseSceneText(
      kHead +
          "[[particle]]\nposition = [1.0, 0.0, 0.0]\n[[particle]]\n"
          "[[constraint]]\ntype = \"rod\"\na = 0\nb = 1\nlength = 2.0\n"
          "[[constraint]]\ntype = \"pivot\"\na = 1\npoint = [0.0, 1.0, 0.0]\nlength = 0.5\n"
          "[[constraint]]\ntype = \"wire\"\na = 0\ncenter = [0.0, 0.0, 0.0]\n"
          "normal = [0.0, 1.0, 0.0]\nradius = 1.0\n"
          "[constraints]\nmethod = \"projection\"\nks = 1.0\nkd = 2.0\ntolerance = 1e-8\n"
          "max_iterations = 50\nshow = false\nsolver = \"cg\"\n"
          "[[rope]]\nstart = [0.0, 0.0, 0.0]\nend = [1.0, 0.0, 0.0]\ncount = 3\nmass = 1.0\n"
          "end_mass = 2.0\nradius = 0.1\ncolor = [1.0, 1.0, 1.0]\nlink = \"spring\"\nks = 5.0\n"
          "kd = 0.1\npin_start = true\npin_end = false\n",
      "ok.toml");
  EXPECT_EQ(s.constraints.defs.size(), 3u);
  EXPECT_EQ(s.constraints.params.method, ConstraintMethod::Projection);
  EXPECT_EQ(s.constraints.params.maxIterations, 50);
  EXPECT_DOUBLE_EQ(s.constraints.params.tolerance, 1e-8);
  EXPECT_FALSE(s.constraints.show);
  EXPECT_FALSE(s.constraints.params.direct);
  EXPECT_DOUBLE_EQ(s.constraints.defs[0].length, 2.0);
  EXPECT_DOUBLE_EQ(s.constraints.defs[1].length, 0.5);
}

// The direct solve (Baraff 1996, sim/constraint_tree.h) gives CG's multipliers on a tree: a
// chain of rods hanging from a pivot, a branch of two rods at its second bead, a bead on a wire
// on its end, all moving; a loop of rods has no tree and is solved by CG.
TEST(Constraints, DirectSolveOnATreeGivesTheMultipliersOfCG) {
  const std::string tree =
      kHead + kGravity +
      "[[particle]]\nposition = [0.3, 1.6, 0.1]\nvelocity = [1.0, 0.5, 0.0]\n"
      "[[particle]]\nposition = [0.7, 1.3, 0.0]\nmass = 0.5\n"
      "[[particle]]\nposition = [1.2, 1.4, -0.2]\nvelocity = [0.0, -2.0, 1.0]\n"
      "[[particle]]\nposition = [0.6, 0.8, 0.3]\nmass = 3.0\n"
      "[[particle]]\nposition = [1.6, 1.0, 0.0]\nvelocity = [0.3, 0.0, 0.0]\n"
      "[[constraint]]\ntype = \"pivot\"\na = 0\npoint = [0.0, 2.0, 0.0]\n"
      "[[constraint]]\ntype = \"rod\"\na = 0\nb = 1\n"
      "[[constraint]]\ntype = \"rod\"\na = 1\nb = 2\n"
      "[[constraint]]\ntype = \"rod\"\na = 3\nb = 1\n"
      "[[constraint]]\ntype = \"rod\"\na = 2\nb = 4\n"
      "[[constraint]]\ntype = \"wire\"\na = 4\ncenter = [1.6, 1.5, 0.0]\n"
      "normal = [1.0, 0.0, 0.0]\n";
  auto direct = worldOf(tree);
  auto cg = worldOf(tree + "[constraints]\nsolver = \"cg\"\ntolerance = 1e-14\n");
  ASSERT_TRUE(direct->particles.constraints()->direct());
  ASSERT_FALSE(cg->particles.constraints()->direct());
  std::vector<double> d(direct->particles.dim());
  direct->particles.derivEval(d.data());
  cg->particles.derivEval(d.data());
  const auto& a = direct->particles.constraints()->multipliers();
  const auto& b = cg->particles.constraints()->multipliers();
  ASSERT_EQ(a.size(), 7u);  // five one-row constraints and a wire's two
  for (std::size_t i = 0; i < a.size(); ++i)
    EXPECT_NEAR(a[i], b[i], 1e-9 * (1.0 + std::abs(b[i]))) << "row " << i;
  EXPECT_GT(std::abs(a[0]), 1.0);  // the pivot carries the weight
  // A triangle of rods closes a loop: CG.
  auto loop = worldOf(kHead +
                      "[[particle]]\n[[particle]]\nposition = [1.0, 0.0, 0.0]\n"
                      "[[particle]]\nposition = [0.0, 1.0, 0.0]\n"
                      "[[constraint]]\ntype = \"rod\"\na = 0\nb = 1\n"
                      "[[constraint]]\ntype = \"rod\"\na = 1\nb = 2\n"
                      "[[constraint]]\ntype = \"rod\"\na = 2\nb = 0\n");
  EXPECT_FALSE(loop->particles.constraints()->direct());
}
