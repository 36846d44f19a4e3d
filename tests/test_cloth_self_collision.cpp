// test_cloth_self_collision.cpp — [[cloth]] self_collision (sim/cloth_self_collision.h).
// Invariants: over every step of a cloth folding onto itself, an independent O(n²) search
// finds no two particles that no spring joins closer than half the thickness, and the same
// search on the same cloth without self_collision does find such a pair; a cloth dropped on
// another stays at least half the thickness above it after settling; the stage's corrections
// keep momentum, never add kinetic energy and stop two particles passing each other within
// one step; the bits are the same on 1, 2 and 3 threads; the keys' errors name
// file:line:column; without self_collision nothing is built and the trace is the same.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "core/parallel.h"
#include "scene/scene_spec.h"
#include "scene/world_builder.h"
#include "self_collision_checks.h"
#include "sim/cloth_self_collision.h"
#include "sim/world.h"
#include "test_helpers.h"

using namespace partsim;
using testutil::closestUnjoined;
using testutil::errorOf;
using testutil::kHead;
using testutil::springPairs;
using testutil::worldOf;

namespace {

// A towel on a rail: a 16 × 15 cloth, 0.6 m × 0.56 m (4 cm between particles), held
// horizontal 0.5 m up by its middle row (pinned) and let go, so its two halves swing down and
// meet below the rail, folded over onto each other. Bending is soft (0.1 N/m per bend
// spring), as a towel's: without self-collision the halves swing through each other. Rows
// 0-6 are one half, 8-14 the other. implicit-euler at dt = 1/30 s, one step per frame.
std::unique_ptr<World> foldingCloth(const std::string& selfCollision) {
  std::string rail = "\npins = [";
  for (int i = 0; i < 16; ++i) rail += (i ? ", [" : "[") + std::to_string(i) + ", 7]";
  return worldOf(testutil::clothDropHead(1.0 / 30, 3.0) +
                 testutil::clothTable({-0.3, 0.5, 0.28}, {0.6, 0.0, 0.0}, {0.0, 0.0, -0.56}, 16, 15,
                                      0.06, selfCollision + rail + "]", 0.1));
}

const std::string& kOn = testutil::kSelfCollision;

double fastest(const World& w) {
  double m = 0.0;
  for (std::size_t i = 0; i < w.particles.count(); ++i)
    m = std::max(
        m, std::hypot(w.particles.v[3 * i], w.particles.v[3 * i + 1], w.particles.v[3 * i + 2]));
  return m;
}

// The closest unjoined pair over every step of `frames` frames (one step per frame here).
double closestOverRun(World& w, int frames, int fps = 30) {
  const auto joined = springPairs(w);
  double best = closestUnjoined(w, joined);
  for (int k = 1; k <= frames; ++k) {
    w.advanceTo(static_cast<double>(k) / fps);
    best = std::min(best, closestUnjoined(w, joined));
  }
  return best;
}

}  // namespace

// Over every step of the fold no two particles that no spring joins come within half the
// thickness; each half ends on its own side of the other, and no particle gets faster than
// 1.5× a free fall from the rail to the hem (a correction adding energy would throw particles
// off at several times that).
TEST(ClothSelfCollision, AFoldingClothNeverBringsUnjoinedParticlesWithinHalfTheThickness) {
  auto w = foldingCloth(kOn);
  ASSERT_NE(w->selfCollision, nullptr);
  const auto joined = springPairs(*w);
  double closest = closestUnjoined(*w, joined), highest = 0.0;
  for (int k = 1; k <= 90; ++k) {  // 3 s, every step
    w->advanceTo(k / 30.0);
    closest = std::min(closest, closestUnjoined(*w, joined));
    highest = std::max(highest, fastest(*w));
  }
  std::printf(
      "    closest unjoined pair %.4f m (thickness 0.04), %lld contacts, %lld broadphase pairs, "
      "fastest %.2f m/s\n",
      closest, w->selfCollision->contacts, w->selfCollision->candidates, highest);
  EXPECT_GE(closest, 0.02);
  EXPECT_GT(w->selfCollision->contacts, 100);  // the halves did meet
  EXPECT_LE(highest, 1.5 * std::sqrt(2 * 9.81 * 0.28));
  const double hemA = w->particles.x[3 * 8 + 2], hemB = w->particles.x[3 * (14 * 16 + 8) + 2];
  EXPECT_GE(hemA - hemB, 0.02);  // hem of rows 0 (started at z = 0.28) still on its side
}

TEST(ClothSelfCollision, WithoutItTheSameFoldPassesWithinHalfTheThickness) {
  auto w = foldingCloth("");
  EXPECT_EQ(w->selfCollision, nullptr);
  const auto joined = springPairs(*w);
  double closest = 1e300, hemGap = 1e300;  // hem of rows 0 minus hem of rows 14, along z
  for (int k = 1; k <= 90; ++k) {
    w->advanceTo(k / 30.0);
    closest = std::min(closest, closestUnjoined(*w, joined));
    hemGap = std::min(hemGap, w->particles.x[3 * 8 + 2] - w->particles.x[3 * (14 * 16 + 8) + 2]);
  }
  EXPECT_LT(closest, 0.02);  // the check above would catch a broken stage
  EXPECT_LT(hemGap, 0.0);    // the halves swung through each other
}

// Two cloths dropped flat, the smaller one 0.25 m above the larger and shifted by half a
// cell, so its particles fall onto the middles of the other's cells (where points collide
// least). After 2 s both rest on the ground, the top one on the bottom one, and through the
// third second the upper one stays on top: its lowest particle at least half the thickness
// above the lower cloth's highest at every frame, the lower cloth at rest.
TEST(ClothSelfCollision, TwoLayersStaySeparatedAfterSettling) {
  const std::string text =
      testutil::clothDropHead(1.0 / 30, 3.0, 0.005) +
      testutil::clothTable({-0.24, 0.05, 0.24}, {0.48, 0, 0}, {0, 0, -0.48}, 13, 13, 0.05, kOn) +
      testutil::clothTable({-0.14, 0.3, 0.14}, {0.28, 0, 0}, {0, 0, -0.28}, 8, 8, 0.02, kOn);
  auto w = worldOf(text);
  ASSERT_NE(w->selfCollision, nullptr);
  double closest = closestOverRun(*w, 60), gap = 1e300, lowerFastest = 0.0, upperFastest = 0.0;
  const auto joined = springPairs(*w);
  const ParticleSystem& ps = w->particles;
  for (int k = 61; k <= 90; ++k) {
    w->advanceTo(k / 30.0);
    closest = std::min(closest, closestUnjoined(*w, joined));
    double lowerTop = -1e300, upperBottom = 1e300;
    for (std::size_t i = 0; i < ps.count(); ++i) {
      const double y = ps.x[3 * i + 1];
      const double speed = std::hypot(ps.v[3 * i], ps.v[3 * i + 1], ps.v[3 * i + 2]);
      if (i < 169) {  // the lower cloth's particles come first
        lowerTop = std::max(lowerTop, y);
        lowerFastest = std::max(lowerFastest, speed);
      } else {
        upperBottom = std::min(upperBottom, y);
        upperFastest = std::max(upperFastest, speed);
      }
    }
    EXPECT_LT(lowerTop, 0.005 + 0.01) << k;  // the lower cloth lies flat on the ground
    gap = std::min(gap, upperBottom - lowerTop);
  }
  std::printf(
      "    closest pair %.4f m; gap between the cloths >= %.4f m; in the third second "
      "the lower cloth at most %.4f m/s, the upper %.4f m/s\n",
      closest, gap, lowerFastest, upperFastest);
  EXPECT_GE(closest, 0.02);
  EXPECT_GE(gap, 0.02);  // the upper one on top of it, not through it
  EXPECT_LT(lowerFastest, 1e-3);
}

// The stage alone on two particles (two one-particle "cloths") that one step carries 2 m
// towards each other head-on, through each other: they end the step apart by the thickness
// on their own sides, with the momentum they had, less kinetic energy, no longer approaching.
TEST(ClothSelfCollision, OnePairKeepsMomentumLosesEnergyAndDoesNotPass) {
  for (const double mb : {1.0, 3.0}) {
    ParticleSystem ps;
    ParticleInit a, b;
    a.x[0] = -0.5;
    a.v[0] = 15.0;
    b.x[0] = 0.5;
    b.v[0] = -5.0;
    b.mass = mb;
    ps.add(a);
    ps.add(b);
    ClothSelfCollision stage(ps, {{0, 1, 0.1, {}}, {1, 1, 0.1, {}}});
    const double p0 = ps.mass[0] * ps.v[0] + ps.mass[1] * ps.v[3];
    const double e0 = ps.kineticEnergy();
    stage.beginStep(ps);
    for (std::size_t i = 0; i < 6; ++i) ps.x[i] += 0.1 * ps.v[i];  // a at 1.0, b at 0.0: crossed
    stage.apply(ps);
    EXPECT_GT(stage.lastSubsteps, 1) << mb;
    EXPECT_NEAR(ps.x[3] - ps.x[0], 0.1, 1e-12) << mb;  // in their order, at the thickness
    EXPECT_NEAR(ps.mass[0] * ps.v[0] + ps.mass[1] * ps.v[3], p0, 1e-12) << mb;
    EXPECT_LT(ps.kineticEnergy(), e0) << mb;
    EXPECT_NEAR(ps.v[3], ps.v[0], 1e-12) << mb;  // inelastic: no longer approaching
    EXPECT_EQ(stage.contacts, 1);
  }
}

// Friction against the normal impulse (Bridson et al. 2002, section 7.1): a pair in contact
// approaching at u_N with a tangential relative speed |u_T| leaves with none of u_N and
// max(0, |u_T| - μ |u_N|) of u_T, along the separation the stage ends with.
TEST(ClothSelfCollision, FrictionTakesMuTimesTheNormalImpulseFromTheSlide) {
  ParticleSystem ps;
  ParticleInit a, b;
  b.x[0] = 0.095;  // 5 mm inside the thickness
  b.v[0] = -1.0;
  b.v[2] = 2.0;
  b.mass = 2.0;
  ps.add(a);
  ps.add(b);
  ClothSelfCollision stage(ps, {{0, 1, 0.1, {}}, {1, 1, 0.1, {}}});
  const double p0[3] = {ps.v[0] + 2.0 * ps.v[3], ps.v[1] + 2.0 * ps.v[4], ps.v[2] + 2.0 * ps.v[5]};
  stage.beginStep(ps);
  for (std::size_t i = 0; i < 6; ++i) ps.x[i] += 1e-3 * ps.v[i];
  const auto split = [&](double& un, double& ut) {  // u = v_b - v_a along the final separation
    double n[3], u[3];
    for (int k = 0; k < 3; ++k) n[k] = ps.x[3 + k] - ps.x[k], u[k] = ps.v[3 + k] - ps.v[k];
    const double len = std::hypot(n[0], n[1], n[2]);
    un = (u[0] * n[0] + u[1] * n[1] + u[2] * n[2]) / len;
    ut = std::sqrt(std::max(0.0, u[0] * u[0] + u[1] * u[1] + u[2] * u[2] - un * un));
  };
  const double e0 = ps.kineticEnergy();
  stage.apply(ps);
  ASSERT_EQ(stage.contacts, 1);
  // The separation is final now; the velocities before, seen along it:
  double unAfter, utAfter;
  split(unAfter, utAfter);
  const double n[3] = {ps.x[3] - ps.x[0], ps.x[4] - ps.x[1], ps.x[5] - ps.x[2]};
  const double len = std::hypot(n[0], n[1], n[2]);
  const double unBefore = (-1.0 * n[0] + 2.0 * n[2]) / len;
  const double utBefore = std::sqrt(5.0 - unBefore * unBefore);
  ASSERT_LT(unBefore, -0.5);
  EXPECT_NEAR(len, 0.1, 1e-12);
  EXPECT_NEAR(unAfter, 0.0, 1e-12);
  EXPECT_NEAR(utAfter, utBefore - ClothSelfCollision::kFriction * -unBefore, 1e-12);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(ps.v[k] + 2.0 * ps.v[3 + k], p0[k], 1e-12) << k;
  EXPECT_LT(ps.kineticEnergy(), e0);
}

// A pinned particle is never moved; the moving one takes the whole correction.
TEST(ClothSelfCollision, APinnedParticleStaysAndItsPartnerTakesThePush) {
  ParticleSystem ps;
  ParticleInit a, b;
  a.pinned = true;
  b.x[1] = 0.5;
  b.v[1] = -10.0;
  ps.add(a);
  ps.add(b);
  ClothSelfCollision stage(ps, {{0, 2, 0.05, {}}});
  stage.beginStep(ps);
  for (std::size_t i = 0; i < 6; ++i) ps.x[i] += 0.1 * ps.v[i];  // b passes a
  stage.apply(ps);
  EXPECT_EQ(ps.x[0], 0.0);
  EXPECT_EQ(ps.x[1], 0.0);
  EXPECT_NEAR(ps.x[4], 0.05, 1e-12);  // b stopped on a's upper side, at the thickness
  EXPECT_NEAR(ps.v[4], 0.0, 1e-12);   // and its approach removed
}

TEST(ClothSelfCollision, SameBitsOnOneTwoAndThreeThreads) {
  std::vector<double> x[3], v[3];
  long long contacts[3];
  for (int t = 1; t <= 3; ++t) {
    parallel::setThreads(t);
    parallel::setGrainOverride(1);  // cut even this small cloth's loops
    auto w = foldingCloth(kOn);
    w->advanceTo(1.5);
    x[t - 1] = w->particles.x;
    v[t - 1] = w->particles.v;
    contacts[t - 1] = w->selfCollision->contacts;
  }
  parallel::setThreads(1);
  parallel::setGrainOverride(0);
  EXPECT_GT(contacts[0], 0);
  for (int t = 1; t < 3; ++t) {
    EXPECT_EQ(contacts[t], contacts[0]);
    ASSERT_EQ(x[t].size(), x[0].size());
    EXPECT_EQ(std::memcmp(x[t].data(), x[0].data(), x[0].size() * sizeof(double)), 0) << t + 1;
    EXPECT_EQ(std::memcmp(v[t].data(), v[0].data(), v[0].size() * sizeof(double)), 0) << t + 1;
  }
}

TEST(ClothSelfCollision, KeysAreValidatedWithFileLineColumn) {
  const std::string c = kHead + "[[cloth]]\n";  // the cloth's keys start on line 4
  EXPECT_CONTAINS(errorOf(c + "self_collision = 1\n"),
                  "bad.toml:4:18: [[cloth]] self_collision: expected true or false, got the "
                  "integer 1");
  EXPECT_CONTAINS(errorOf(c + "self_collision = true\nthickness = 0.0\n"),
                  "bad.toml:5:13: [[cloth]] thickness: expected a thickness in metres, > 0, got 0");
  EXPECT_CONTAINS(errorOf(c + "self_collision = true\nthickness = -0.01\n"),
                  "bad.toml:5:13: [[cloth]] thickness: expected a thickness in metres, > 0");
  EXPECT_CONTAINS(errorOf(c + "self_collision = true\nthickness = \"thin\"\n"),
                  "bad.toml:5:13: [[cloth]] thickness: expected a thickness in metres, > 0, got "
                  "the string");
  EXPECT_CONTAINS(errorOf(c + "thickness = 0.02\n"),
                  "bad.toml:4:13: [[cloth]] thickness: only used with self_collision = true");
  EXPECT_CONTAINS(errorOf(c + "self_colision = true\n"), "did you mean 'self_collision'?");
}

TEST(ClothSelfCollision, ThicknessDefaultsToTwiceTheRadius) {
  const auto spec = [](const std::string& keys) {
    return parseSceneText(kHead + "[[cloth]]\n" + keys, "t.toml").cloths.at(0).params;
  };
  EXPECT_FALSE(spec("").selfCollision);
  EXPECT_TRUE(spec("self_collision = true\n").selfCollision);
  EXPECT_NEAR(spec("self_collision = true\n").thickness, 0.02, 1e-9);  // radius 0.01 (a float)
  EXPECT_NEAR(spec("radius = 0.015\nself_collision = true\n").thickness, 0.03, 1e-9);
  EXPECT_EQ(spec("self_collision = true\nthickness = 0.05\n").thickness, 0.05);
}

// Without self_collision no stage is built and nothing of it appears in the summary; with it
// but a thickness no pair ever comes near, the stage runs and changes no bit: the cloth
// scene's trace without it is the trace of before.
TEST(ClothSelfCollision, WithoutItNothingIsBuiltAndTheClothSceneIsUnchanged) {
  std::string base = testutil::readFile(testutil::scenePath("cloth"));
  for (const char* key : {"self_collision", "thickness"}) {  // cloth.toml without the keys
    const auto at = base.find(std::string("\n") + key + " ");
    if (at != std::string::npos) base.erase(at, base.find('\n', at + 1) - at);
  }
  auto off = worldOf(base);
  EXPECT_EQ(off->selfCollision, nullptr);
  for (const auto& e : off->effectTimings()) EXPECT_NE(e.name, "cloth self-collision");
  const auto at = base.find("[[cloth]]\n") + 10;
  auto idle =
      worldOf(base.substr(0, at) + "self_collision = true\nthickness = 1e-9\n" + base.substr(at));
  ASSERT_NE(idle->selfCollision, nullptr);
  for (int k = 1; k <= 30; ++k) {
    off->advanceTo(k / 30.0);
    idle->advanceTo(k / 30.0);
  }
  EXPECT_EQ(idle->selfCollision->contacts, 0);
  EXPECT_EQ(std::memcmp(off->particles.x.data(), idle->particles.x.data(),
                        off->particles.x.size() * sizeof(double)),
            0);
  EXPECT_EQ(std::memcmp(off->particles.v.data(), idle->particles.v.data(),
                        off->particles.v.size() * sizeof(double)),
            0);
}

// `partsim check` names the thickness and warns where a layer could slip between particles:
// the default cloth (1 m, 20 × 20) is 5.26 cm apart, so half a cell's diagonal is 3.72 cm.
TEST(ClothSelfCollision, CheckWarnsWhenThinnerThanHalfACellDiagonal) {
  const auto dir = testutil::freshDir("self_collision_check");
  for (const auto& [thickness, warns] : {std::pair{"0.03", true}, std::pair{"0.04", false}}) {
    const auto scene = testutil::writeFile(
        dir / "s.toml",
        kHead + "[[cloth]]\nself_collision = true\nthickness = " + thickness + "\n");
    const auto r = testutil::run("check " + scene);
    EXPECT_EQ(r.status, 0) << r.out;
    EXPECT_CONTAINS(r.out, std::string("self-collision at ") + thickness + " m");
    EXPECT_EQ(
        r.out.find("warning: not above half a grid cell's diagonal, 0.0372 m") != std::string::npos,
        warns)
        << r.out;
  }
}

// A frame retried from a snapshot (--substep-on-instability) starts from the same state,
// the stage's resting marks included: restored and run again, the same bits.
TEST(ClothSelfCollision, ASnapshotRestoresTheStageToo) {
  auto w = foldingCloth(kOn);
  w->advanceTo(0.8);  // the halves are meeting: contacts and resting marks
  const auto start = w->snapshot();
  w->advanceTo(1.2);
  const std::vector<double> x = w->particles.x, v = w->particles.v;
  EXPECT_FALSE(w->selfCollision->restingMarks().empty());
  w->restore(*start);
  w->advanceTo(1.2);
  EXPECT_EQ(std::memcmp(w->particles.x.data(), x.data(), x.size() * sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(w->particles.v.data(), v.data(), v.size() * sizeof(double)), 0);
}

// Step 2's sweeps skip the pairs found apart that no push has moved since: over every step of
// the towel's fold and of scenes/cloth-fold.toml's crumple (its first 2 s), positions and
// velocities are bit for bit those of testing every pair in every sweep, with fewer tests.
TEST(ClothSelfCollision, SkippingPairsFoundApartGivesTheSamePushesBitForBit) {
  const auto compare = [](const std::function<std::unique_ptr<World>()>& make, int frames,
                          double fps) {
    auto skip = make(), every = make();
    every->selfCollision->skipApartPairs = false;
    const std::size_t bytes = skip->particles.x.size() * sizeof(double);
    for (int k = 1; k <= frames; ++k) {
      skip->advanceTo(k / fps);
      every->advanceTo(k / fps);
      ASSERT_EQ(std::memcmp(skip->particles.x.data(), every->particles.x.data(), bytes), 0) << k;
      ASSERT_EQ(std::memcmp(skip->particles.v.data(), every->particles.v.data(), bytes), 0) << k;
    }
    EXPECT_GT(skip->selfCollision->contacts, 100);  // the layers did meet and were pushed
    EXPECT_EQ(skip->selfCollision->contacts, every->selfCollision->contacts);
    EXPECT_LT(skip->selfCollision->pushTests, every->selfCollision->pushTests);
  };
  compare([] { return foldingCloth(kOn); }, 45, 30.0);  // 1.5 s: the swing and the fold
  compare(
      [] {
        return buildWorld(parseScene(std::string(PARTSIM_SOURCE_DIR) + "/scenes/cloth-fold.toml"));
      },
      60, 30.0);
}
