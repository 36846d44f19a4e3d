// test_stability_cloth.cpp — stiff cloth at a frame-sized step.
// Invariants: under implicit-euler a stiff hanging cloth at dt = 1/30 s stays finite, keeps
// its total energy (kinetic + gravity + springs) within 25 % above the start (the linearised
// step stores a little in the springs at large rotations) and ends below it, and stretches its
// structural links by less than 2 % on average; under every explicit method the same cloth is
// stopped by the blow-up guard (`partsim render` exits 3, names step, time, particle and the
// springs, and leaves the output folder untouched); a cloth dropped onto the ground under
// implicit-euler, for several sizes, steps and 1e-12 m perturbations of its initial positions,
// never goes below the ground and never moves faster than its free fall allows (an earlier build
// blew up to 51 m/s here when only the rounding order of the CG vector algebra changed); a
// self-colliding cloth thrown onto another at frame-sized steps, several thicknesses per step,
// stays on top of it with no two unjoined particles within half the thickness.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "self_collision_checks.h"
#include "sim/forces/spring.h"
#include "sim/random.h"
#include "sim/world.h"
#include "test_helpers.h"

using namespace partsim;
using testutil::freshDir;
using testutil::readFile;
using testutil::run;
using testutil::writeFile;

namespace {

// 21 × 21 cloth, 0.4 kg (0.9 g per particle), ks_structural = 5000 N/m: ks·h²/m ≈ 6100 at
// h = 1/30 s, three orders of magnitude past what explicit methods survive.
std::string stiffCloth(const std::string& integrator, const std::string& pins) {
  return R"([scene]
name = "stiff-cloth"
duration = 1.0
fps = 30
[solver]
integrator = ")" +
         integrator + R"("
dt = 0.033333333333333333
cg_tolerance = 1e-6
cg_max_iterations = 2000
[[cloth]]
origin = [-0.5, 1.5, 0.0]
u = [1.0, 0.0, 0.0]
v = [0.0, 0.0, -1.0]
resolution = [21, 21]
mass = 0.4
ks_structural = 5000.0
kd_structural = 0.5
ks_shear = 1250.0
kd_shear = 0.1
ks_bend = 250.0
kd_bend = 0.02
pins = )" +
         pins +
         R"(
[[force]]
type = "gravity"
)";
}

double meanStrain(const ParticleSystem& ps, const DampedSprings& s) {
  double sum = 0.0;
  for (const SpringDef& d : s.springs()) {
    const double* a = &ps.x[3 * d.a];
    const double* b = &ps.x[3 * d.b];
    sum += (std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]) - d.rest) / d.rest;
  }
  return sum / static_cast<double>(s.springs().size());
}

double fastest(const ParticleSystem& ps) {
  double m = 0.0;
  for (std::size_t i = 0; i < ps.count(); ++i)
    m = std::max(m, std::hypot(ps.v[3 * i], ps.v[3 * i + 1], ps.v[3 * i + 2]));
  return m;
}

// A cloth tilted by 37° (one edge 0.6 m above the other), its low edge 0.6 m above a
// ground plane with restitution 0 and friction 0.5: it lands edge first and folds over.
std::string dropScene(int res, double dt, double ks) {
  char buf[1024];
  std::snprintf(buf, sizeof buf, R"([scene]
name = "drop"
[solver]
integrator = "implicit-euler"
dt = %.17g
cg_tolerance = 1e-6
cg_max_iterations = 1000
[[cloth]]
origin = [-0.5, 0.6, 0.5]
u = [0.96, 0.28, 0.0]
v = [0.0, 0.6, -0.8]
resolution = [%d, %d]
mass = 0.4
ks_structural = %.17g
ks_shear = %.17g
ks_bend = %.17g
[[force]]
type = "gravity"
[[collider]]
type = "plane"
restitution = 0.0
friction = 0.5
)",
                dt, res, res, ks, ks / 4, ks / 20);
  return buf;
}

struct DropResult {
  double fastest = 0.0, lowest = 1e9, e0 = 0.0, eFinal = 0.0;
};

DropResult drop(int res, double dt, double ks, int seed) {
  auto w = testutil::worldOf(dropScene(res, dt, ks));
  Pcg32 rng(static_cast<std::uint64_t>(seed));
  if (seed > 0)  // perturb every initial coordinate by up to 1e-12 m
    for (double& c : w->particles.x) c += 1e-12 * rng.symmetric();
  DropResult r;
  r.e0 = w->energy();
  for (int k = 1; k <= 90; ++k) {  // 3 s
    w->advanceTo(k / 30.0);
    EXPECT_NO_THROW(w->checkStable());
    r.fastest = std::max(r.fastest, fastest(w->particles));
    for (std::size_t i = 0; i < w->particles.count(); ++i)
      r.lowest = std::min(r.lowest, w->particles.x[3 * i + 1]);
  }
  r.eFinal = w->energy();
  return r;
}

}  // namespace

TEST(StiffCloth, ImplicitEulerAtAFrameStepStaysFiniteDissipatesAndBarelyStretches) {
  auto w = testutil::worldOf(stiffCloth("implicit-euler", "[\"top-corners\"]"));
  const ParticleSystem& ps = w->particles;
  const DampedSprings* structural = nullptr;
  for (const auto& f : ps.forces())
    if (f->name().rfind("cloth structural", 0) == 0)
      structural = dynamic_cast<const DampedSprings*>(f.get());
  ASSERT_NE(structural, nullptr);
  const double e0 = w->energy();
  double worstEnergy = e0, worstStrain = 0.0;
  for (int k = 1; k <= 90; ++k) {  // 3 s, one step per frame
    w->advanceTo(k / 30.0);
    ASSERT_NO_THROW(w->checkStable()) << "t = " << k / 30.0;
    worstEnergy = std::max(worstEnergy, w->energy());
    worstStrain = std::max(worstStrain, meanStrain(ps, *structural));
  }
  std::printf("    energy %.4g J -> max %.4g J, final %.4g J; mean structural strain max %.3f %%\n",
              e0, worstEnergy, w->energy(), 100 * worstStrain);
  // Bounded: the linearised step (one Newton iteration of backward Euler) of a stiff cloth
  // swinging through large rotations lengthens its springs slightly at each step (the
  // tangential move h·v leaves a rotated link (h v)²/2L too long), which stores energy: at
  // 1/30 s this reaches +11 % at the first swing (measured; the same with cg_tolerance
  // 1e-10), never more, and the cloth then loses energy. Bound: +25 %.
  EXPECT_LE(worstEnergy, 1.25 * e0);
  EXPECT_LT(w->energy(), e0 - 0.5);  // it did swing down (the free edge falls ~1 m: ~2 J)
  EXPECT_LT(worstStrain, 0.02);
}

TEST(StiffCloth, ExplicitMethodsAreStoppedByTheGuardAndWriteNothing) {
  const auto dir = freshDir("stiff_cloth_explicit");
  for (const char* method : {"euler", "midpoint", "rk4", "symplectic-euler", "verlet"}) {
    const auto scene =
        writeFile(dir / (std::string(method) + ".toml"), stiffCloth(method, "[\"top-corners\"]"));
    const auto out = dir / (std::string("out-") + method);
    std::filesystem::create_directories(out);
    writeFile(out / "frame_00000.png", "an earlier run's frame");
    writeFile(out / "notes.txt", "keep me");
    const auto r = run("render " + scene + " -o " + out.string() + " --size 32x24 -q");
    EXPECT_EQ(r.status, 3) << method << ": " << r.out;
    EXPECT_CONTAINS(r.out, "unstable by step ");
    EXPECT_CONTAINS(r.out, "(t = ");
    EXPECT_CONTAINS(r.out, ": particle ");
    EXPECT_CONTAINS(r.out, "cloth structural springs");
    EXPECT_CONTAINS(r.out, std::string("integrator ") + method);
    // Nothing written, nothing removed: the staging folder is gone, the old files remain.
    EXPECT_EQ(testutil::listDir(out), (std::set<std::string>{"frame_00000.png", "notes.txt"}))
        << method;
    EXPECT_EQ(readFile(out / "frame_00000.png"), "an earlier run's frame");
  }
}

// Cloth (ks_structural = 600 N/m, as in scenes/cloth.toml) dropped edge first onto the
// ground: 11² and 21² particles, dt = 1/30 and 1/60 s, unperturbed and two 1e-12 m
// perturbations each. The top edge falls 1.2 m: 4.85 m/s; no particle may exceed 1.5× that
// (a blow-up reaches tens of m/s), none goes below the ground, and the cloth ends at rest
// with less energy than it started with.
TEST(ClothDrop, RobustToSizeStepAndTinyPerturbations) {
  const double freeFall = std::sqrt(2 * 9.81 * 1.2);
  for (int res : {11, 21})
    for (double dt : {1.0 / 30, 1.0 / 60})
      for (int seed = 0; seed < 3; ++seed) {
        const DropResult r = drop(res, dt, 600.0, seed);
        EXPECT_LE(r.fastest, 1.5 * freeFall) << res << " " << dt << " " << seed;
        EXPECT_GE(r.lowest, -1e-9) << res << " " << dt << " " << seed;
        EXPECT_LT(r.eFinal, r.e0) << res << " " << dt << " " << seed;
      }
}

// The same drop with a stiff cloth (ks_structural = 5000 N/m, ks·h²/m ≈ 6000 at 1/30 s), and
// 31² too. Before collisions were solved inside the implicit step, a particle that crossed
// the ground was put back on it afterwards, compressing its stiff springs by up to h·v
// (½ ks (h v)² each), and explicit kinetic friction mu·N with N that spring force turned it
// into sliding at 8–20 m/s. Now such particles are constrained to land on the ground inside
// the solve (ImplicitSystem::constrainCrossings), and the drop stays below free-fall speed.
TEST(ClothDrop, StiffClothDropStaysBelowFreeFallSpeedAndDissipates) {
  const double freeFall = std::sqrt(2 * 9.81 * 1.2);
  double fastest = 0.0, lowest = 1e9, worstRatio = 0.0;
  for (int res : {11, 21, 31})
    for (double dt : {1.0 / 30, 1.0 / 60})
      for (int seed = 0; seed < 3; ++seed) {
        const DropResult r = drop(res, dt, 5000.0, seed);
        EXPECT_LE(r.fastest, 1.5 * freeFall) << res << " " << dt << " " << seed;
        EXPECT_GE(r.lowest, -1e-9) << res << " " << dt << " " << seed;
        EXPECT_LT(r.eFinal, r.e0) << res << " " << dt << " " << seed;
        fastest = std::max(fastest, r.fastest);
        lowest = std::min(lowest, r.lowest);
        worstRatio = std::max(worstRatio, r.eFinal / r.e0);
      }
  std::printf(
      "    fastest %.3f m/s (free fall %.3f), lowest %.3g m, final/initial energy <= %.3g\n",
      fastest, freeFall, lowest, worstRatio);
}

// Self-collision where a step is many thicknesses long: a 9 × 9 cloth (0.32 m, 4 cm apart)
// thrown down at 8 m/s onto a 21 × 21 one lying on the ground, both self_collision with a
// thickness of 4 cm, implicit-euler at dt = 1/30 and 1/60 s: the thrown cloth moves 13–27 cm,
// 3–7 thicknesses, in a step. Over every step no two particles that no spring joins come
// within half the thickness (the O(n²) check), the thrown cloth ends above the other one,
// the stage needed more than one substep, and the energy never rose. Its particles fall onto
// the middles of the lower cloth's cells (the two grids are half a cell apart), where points
// collide least: without self_collision it falls through, between them, to the ground.
namespace {

struct ThrowResult {
  double closest = 1e300;  // the closest unjoined pair over every step
  double gap = 0.0;        // lowest particle of the thrown cloth - highest of the lower one
  int mostSubsteps = 0;
  double e0 = 0.0, highest = 0.0;
};

ThrowResult throwOnto(double dt, bool selfCollision) {
  const std::string keys = selfCollision ? testutil::kSelfCollision : "";
  auto w = testutil::worldOf(
      testutil::clothDropHead(dt, 1.0) +
      testutil::clothTable({-0.4, 0.005, 0.4}, {0.8, 0, 0}, {0, 0, -0.8}, 21, 21, 0.1, keys) +
      testutil::clothTable({-0.14, 0.4, 0.18}, {0.32, 0, 0}, {0, 0, -0.32}, 9, 9, 0.02, keys));
  ParticleSystem& ps = w->particles;
  constexpr std::size_t kLower = 21 * 21;
  for (std::size_t i = kLower; i < ps.count(); ++i) ps.v[3 * i + 1] = -8.0;
  const auto joined = testutil::springPairs(*w);
  ThrowResult r;
  r.e0 = r.highest = w->energy();
  const int steps = static_cast<int>(std::lround(1.0 / dt));
  for (int k = 1; k <= steps; ++k) {  // 1 s, one step at a time
    w->advanceTo(k * dt);
    EXPECT_NO_THROW(w->checkStable());
    r.closest = std::min(r.closest, testutil::closestUnjoined(*w, joined));
    r.highest = std::max(r.highest, w->energy());
    if (w->selfCollision) r.mostSubsteps = std::max(r.mostSubsteps, w->selfCollision->lastSubsteps);
  }
  double lowerTop = -1e300, upperBottom = 1e300;
  for (std::size_t i = 0; i < ps.count(); ++i) {
    const double y = ps.x[3 * i + 1];
    if (i < kLower)
      lowerTop = std::max(lowerTop, y);
    else
      upperBottom = std::min(upperBottom, y);
  }
  r.gap = upperBottom - lowerTop;
  return r;
}

}  // namespace

TEST(ClothSelfCollision, AClothThrownOntoAnotherAtFrameStepsStaysOnTop) {
  for (const double dt : {1.0 / 30, 1.0 / 60}) {
    const ThrowResult on = throwOnto(dt, true);
    std::printf(
        "    dt %.4f: closest %.4f m, gap %.4f m, up to %d substeps, energy %.3g -> max %.3g J\n",
        dt, on.closest, on.gap, on.mostSubsteps, on.e0, on.highest);
    EXPECT_GE(on.closest, 0.02) << dt;
    EXPECT_GE(on.gap, 0.02) << dt;
    EXPECT_GT(on.mostSubsteps, 1) << dt;
    EXPECT_LE(on.highest, on.e0 + 1e-9) << dt;
    const ThrowResult off = throwOnto(dt, false);
    EXPECT_LT(off.gap, 0.02) << dt;  // through the lower cloth, between its particles
  }
}
