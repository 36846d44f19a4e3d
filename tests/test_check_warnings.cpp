// test_check_warnings.cpp — every warning of `partsim check` (app/check_warnings.h) is
// triggered by a scene made for it, names the culprit, and is absent from the same scene
// fixed; the stability rule is checked against closed forms (the integrators' limits on the
// test equation); the run-time hint of the blow-up guard names what implicit Euler treats
// explicitly and does not suggest implicit Euler when it is in use.
#include <gtest/gtest.h>

#include <cmath>

#include "app/check_warnings.h"
#include "test_helpers.h"

using namespace partsim;
using namespace testutil;

namespace {

SceneSpec sceneOf(const std::string& body, const std::string& head = kHead) {
  return parseSceneText(head + body, "warn.toml");
}

std::vector<CheckWarning> warningsOf(const SceneSpec& s, const RunLimits& l = {}) {
  return checkWarnings(s, estimateRunSize(s), l);
}

std::vector<CheckWarning> ofKind(const std::vector<CheckWarning>& all, const std::string& kind) {
  std::vector<CheckWarning> out;
  for (const auto& w : all)
    if (w.kind == kind) out.push_back(w);
  return out;
}

std::string dump(const std::vector<CheckWarning>& all) {
  std::string s;
  for (const auto& w : all) s += w.kind + ": " + w.message + "\n";
  return s;
}

// Two particles of 0.01 kg joined by a spring of stiffness ks, one pinned.
std::string springPair(double ks, double kd = 0.0) {
  return "[[particle]]\nposition = [0.0, 1.0, 0.0]\nmass = 0.01\npinned = true\n"
         "[[particle]]\nposition = [0.0, 0.5, 0.0]\nmass = 0.01\n"
         "[[spring]]\na = 0\nb = 1\nks = " +
         std::to_string(ks) + "\nkd = " + std::to_string(kd) + "\n";
}

// A head with the duration and a [solver] table.
std::string head(const std::string& integrator, double dt, double duration = 1.0) {
  return "[scene]\nname = \"t\"\nduration = " + std::to_string(duration) +
         "\nfps = 10\n[solver]\nintegrator = \"" + integrator + "\"\ndt = " + std::to_string(dt) +
         "\n";
}

}  // namespace

// ---- stiffness ------------------------------------------------------------------------------

TEST(CheckStiffness, ASpringBeyondSymplecticEulersLimitIsTheCulpritWithImplicitEulerSuggested) {
  // One end pinned: the free particle's row of M^-1 K has 2 ks / m (Gershgorin) = 2e6 s^-2,
  // w h = sqrt(2e6) * 0.002 = 2.83 > 2, symplectic Euler's limit: it grows.
  const auto w =
      ofKind(warningsOf(sceneOf(springPair(1e4), head("symplectic-euler", 0.002))), "stiffness");
  ASSERT_EQ(w.size(), 1u) << dump(w);
  EXPECT_CONTAINS(w[0].message, "the culprit: [[spring]] at [[particle]] 1");
  EXPECT_CONTAINS(w[0].message, "2·Σks·h²/m = 8");
  EXPECT_CONTAINS(w[0].message, "or integrator = \"implicit-euler\"");
  // At w h = 1.9 (dt 0.00134) it is stable: no warning.
  EXPECT_TRUE(
      ofKind(warningsOf(sceneOf(springPair(1e4), head("symplectic-euler", 0.00134))), "stiffness")
          .empty());
  // Implicit Euler treats springs implicitly: never flagged.
  EXPECT_TRUE(
      ofKind(warningsOf(sceneOf(springPair(1e4), head("implicit-euler", 0.05))), "stiffness")
          .empty());
}

TEST(CheckStiffness, TheSuggestedStepIsWithinTheIntegratorsClosedFormLimit) {
  // Undamped: symplectic Euler is stable for w h < 2, rk4 for w h < 2 sqrt(2); the safe step
  // of the message is just below these (growth <= 10 over the run).
  const double w = std::sqrt(2e6);
  for (const auto& [integ, limit] :
       std::vector<std::pair<std::string, double>>{{"symplectic-euler", 2.0}, {"rk4", 2.828}}) {
    const auto all = ofKind(warningsOf(sceneOf(springPair(1e4), head(integ, 0.004))), "stiffness");
    ASSERT_EQ(all.size(), 1u) << integ;
    const std::string& m = all[0].message;
    const std::size_t at = m.find("Use dt ≤ ");
    ASSERT_NE(at, std::string::npos) << m;
    const double safe = std::stod(m.substr(at + std::string("Use dt ≤ ").size()));
    EXPECT_LE(safe * w, limit * 1.01) << integ << ": " << m;
    EXPECT_GE(safe * w, limit * 0.9) << integ << ": " << m;
  }
}

TEST(CheckStiffness, WindUnderImplicitEulerIsNamedAndImplicitEulerIsNotSuggested) {
  // The case: wind (no Jacobians) on a light particle under implicit Euler.
  // k h / m = 0.1 * 0.05 / 0.001 = 5 > 2: the explicit part grows by |1 - 5| = 4 per step.
  const std::string body = "[[particle]]\nposition = [0.0, 1.0, 0.0]\nmass = 0.001\n" +
                           springPair(10.0) +
                           "[[force]]\ntype = \"wind\"\nvelocity = [1.0, 0.0, 0.0]\nk = 0.1\n";
  const auto w = ofKind(warningsOf(sceneOf(body, head("implicit-euler", 0.05))), "stiffness");
  ASSERT_EQ(w.size(), 1u) << dump(w);
  EXPECT_CONTAINS(w[0].message, "the culprit: [[force]] 0 (wind)");
  EXPECT_CONTAINS(w[0].message, "k·h/m = 5");
  EXPECT_CONTAINS(w[0].message,
                  "implicit-euler is in use but treats [[force]] 0 (wind) explicitly");
  EXPECT_EQ(w[0].message.find("or integrator"), std::string::npos) << w[0].message;
  // Drag of the same k is implicit there: no warning.
  const std::string drag =
      "[[particle]]\nposition = [0.0, 1.0, 0.0]\nmass = 0.001\n"
      "[[force]]\ntype = \"drag\"\nk = 0.1\n";
  EXPECT_TRUE(ofKind(warningsOf(sceneOf(drag, head("implicit-euler", 0.05))), "stiffness").empty());
  // ...but not under rk4 (|R(-5)| = 13.7 > 1).
  const auto rk = ofKind(warningsOf(sceneOf(drag, head("rk4", 0.05))), "stiffness");
  ASSERT_EQ(rk.size(), 1u);
  EXPECT_CONTAINS(rk[0].message, "[[force]] 0 (drag) under rk4");
}

TEST(CheckStiffness, TheLargestGrowthComesFirstAsTheCulprit) {
  // A stiff spring and drag on the same light particle, both unstable under euler; the spring
  // (w h = 4.5) grows faster than the drag (k h / m = 2.5: |1 - 2.5| = 1.5).
  const std::string body = springPair(1e5) + "[[force]]\ntype = \"drag\"\nk = 12.5\n";
  const auto w = ofKind(warningsOf(sceneOf(body, head("euler", 0.002))), "stiffness");
  ASSERT_EQ(w.size(), 2u) << dump(w);
  EXPECT_CONTAINS(w[0].message, "the culprit: [[spring]]");
  EXPECT_CONTAINS(w[1].message, "also: [[force]] 0 (drag)");
}

// ---- colliders -------------------------------------------------------------------------------

const char* const kGravity = "[[force]]\ntype = \"gravity\"\n";

TEST(CheckColliders, ASphereAboveWhereAnyParticleCanRiseIsUnreachable) {
  // Thrown up at 3 m/s from y = 1: reaches 1 + 9 / 19.62 = 1.46 m; a sphere from 4.5 m up.
  const std::string ball = "[[particle]]\nposition = [0.0, 1.0, 0.0]\nvelocity = [0.0, 3.0, 0.0]\n";
  const std::string sphere =
      "[[collider]]\ntype = \"sphere\"\ncenter = [0.0, 5.0, 0.0]\nradius = 0.5\n";
  const auto w = ofKind(warningsOf(sceneOf(ball + kGravity + sphere)), "unreachable");
  ASSERT_EQ(w.size(), 1u);
  EXPECT_CONTAINS(w[0].message, "[[collider]] 0 (sphere) is out of reach");
  EXPECT_CONTAINS(w[0].message, "3.04 m above");
  // Thrown at 9 m/s it reaches 5.1 m: no warning.
  const std::string fast = "[[particle]]\nposition = [0.0, 1.0, 0.0]\nvelocity = [0.0, 9.0, 0.0]\n";
  EXPECT_TRUE(ofKind(warningsOf(sceneOf(fast + kGravity + sphere)), "unreachable").empty());
  // A spring could pull it up: not judged.
  EXPECT_TRUE(ofKind(warningsOf(sceneOf(springPair(10) + ball + kGravity + sphere)), "unreachable")
                  .empty());
}

TEST(CheckColliders, APlaneWhoseNormalPointsAwayFromEveryParticleIsFlagged) {
  const std::string body = "[[particle]]\nposition = [0.0, 1.0, 0.0]\n" + std::string(kGravity) +
                           "[[collider]]\ntype = \"plane\"\nnormal = [0.0, -1.0, 0.0]\n";
  const auto w = ofKind(warningsOf(sceneOf(body)), "wrong-side");
  ASSERT_EQ(w.size(), 1u);
  EXPECT_CONTAINS(w[0].message, "every particle starts behind [[collider]] 0 (plane)");
  const std::string fixed = "[[particle]]\nposition = [0.0, 1.0, 0.0]\n" + std::string(kGravity) +
                            "[[collider]]\ntype = \"plane\"\nnormal = [0.0, 1.0, 0.0]\n";
  EXPECT_TRUE(ofKind(warningsOf(sceneOf(fixed)), "wrong-side").empty());
}

TEST(CheckColliders, AHiddenPlaneAboveTheDrawnGroundIsAnInvisibleFloor) {
  const std::string ball = "[[particle]]\nposition = [0.0, 2.0, 0.0]\n" + std::string(kGravity);
  auto plane = [](double y, bool show) {
    return "[[collider]]\ntype = \"plane\"\npoint = [0.0, " + std::to_string(y) +
           ", 0.0]\nshow = " + (show ? "true" : "false") + "\n";
  };
  const auto w = ofKind(warningsOf(sceneOf(ball + plane(0.5, false))), "hidden-floor");
  ASSERT_EQ(w.size(), 1u);
  EXPECT_CONTAINS(w[0].message, "[[collider]] 0 (plane, show = false) lies 0.5 m above");
  EXPECT_TRUE(ofKind(warningsOf(sceneOf(ball + plane(0.5, true))), "hidden-floor").empty());
  EXPECT_TRUE(ofKind(warningsOf(sceneOf(ball + plane(0.005, false))), "hidden-floor").empty());
  // The ground moved up to the plane: fine; the ground off: nothing to float above.
  EXPECT_TRUE(
      ofKind(warningsOf(sceneOf(ball + plane(0.5, false) + "[render]\nground_height = 0.5\n")),
             "hidden-floor")
          .empty());
  EXPECT_TRUE(ofKind(warningsOf(sceneOf(ball + plane(0.5, false) + "[render]\nground = false\n")),
                     "hidden-floor")
                  .empty());
}

TEST(CheckColliders, ADrawnSphereMuchLargerThanWhereParticlesStopIsFlagged) {
  // Point contacts: a particle of radius 0.02 stops with its centre at 0.3, its surface at
  // 0.28; drawn at 0.6 it sinks 0.32 m into the drawn ball.
  const std::string ball =
      "[[particle]]\nposition = [0.0, 2.0, 0.0]\nradius = 0.02\n" + std::string(kGravity);
  auto sphere = [](double drawn) {
    return "[[collider]]\ntype = \"sphere\"\nradius = 0.3\nshow = true\ndraw_radius = " +
           std::to_string(drawn) + "\n";
  };
  const auto w = ofKind(warningsOf(sceneOf(ball + sphere(0.6))), "collider-radius");
  ASSERT_EQ(w.size(), 1u);
  EXPECT_CONTAINS(w[0].message, "sink 0.32 m into it");
  EXPECT_TRUE(ofKind(warningsOf(sceneOf(ball + sphere(0.29))), "collider-radius").empty());
  EXPECT_TRUE(ofKind(warningsOf(sceneOf(ball + sphere(0.3))), "collider-radius").empty());
  // Far smaller: they float.
  const auto f = ofKind(warningsOf(sceneOf(ball + sphere(0.1))), "collider-radius");
  ASSERT_EQ(f.size(), 1u);
  EXPECT_CONTAINS(f[0].message, "float 0.18 m off it");
}

TEST(CheckColliders, ADrawnBoxWhoseMarginDisagreesWithTheParticleRadiusIsFlagged) {
  // A container of 0.05 m particles, point contacts: drawn 0.05 m larger it fits; drawn
  // 0.3 m larger the particles float 0.25 m off its faces.
  const std::string ball =
      "[[particle]]\nposition = [0.0, 1.0, 0.0]\nradius = 0.05\n" + std::string(kGravity);
  auto box = [](double margin) {
    return "[[collider]]\ntype = \"box\"\nshow = true\ndraw_margin = " + std::to_string(margin) +
           "\n";
  };
  const auto w = ofKind(warningsOf(sceneOf(ball + box(0.3))), "collider-radius");
  ASSERT_EQ(w.size(), 1u);
  EXPECT_CONTAINS(w[0].message, "[[collider]] 0 (box)");
  EXPECT_CONTAINS(w[0].message, "float 0.25 m off its drawn faces; draw_margin = 0.05 fits");
  EXPECT_TRUE(ofKind(warningsOf(sceneOf(ball + box(0.05))), "collider-radius").empty());
  // With [collisions] particles they stop at their radius: a margin of 0.3 is 0.3 too much.
  const auto c = ofKind(warningsOf(sceneOf(ball + box(0.3) + "[collisions]\nparticles = true\n")),
                        "collider-radius");
  ASSERT_EQ(c.size(), 1u);
  EXPECT_CONTAINS(c[0].message, "float 0.3 m off");
}

TEST(CheckSpeed, AParticleMovingMoreThanItsRadiusPerStepWithContactsIsFlagged) {
  auto scene = [](double v) {
    return "[[particle]]\nposition = [0.0, 1.0, 0.0]\nvelocity = [" + std::to_string(v) +
           ", 0.0, 0.0]\nradius = 0.01\n[collisions]\nparticles = true\n";
  };
  const auto w =
      ofKind(warningsOf(sceneOf(scene(100.0), head("symplectic-euler", 0.001))), "speed");
  ASSERT_EQ(w.size(), 1u);
  EXPECT_CONTAINS(w[0].message, "move 0.1 m per step");
  EXPECT_CONTAINS(w[0].message, "the smallest particle radius (0.01 m)");
  EXPECT_CONTAINS(w[0].message, "use dt ≤ 0.0001");
  EXPECT_TRUE(
      ofKind(warningsOf(sceneOf(scene(5.0), head("symplectic-euler", 0.001))), "speed").empty());
}

// ---- run size --------------------------------------------------------------------------------

TEST(CheckRunSize, FramesStepsAndOutputFollowTheSceneAndBigRunsAreFlagged) {
  const SceneSpec s =
      sceneOf("[[particle]]\nposition = [0.0, 1.0, 0.0]\n", head("symplectic-euler", 0.01, 2.0));
  const RunSize r = estimateRunSize(s);
  EXPECT_EQ(r.frames, 21);         // round(2 * 10) + 1
  EXPECT_DOUBLE_EQ(r.steps, 200);  // 20 frame steps of 10 steps
  EXPECT_DOUBLE_EQ(r.particleSteps, 200);
  EXPECT_NEAR(r.outputBytes, 21.0 * 1280 * 720 * 0.17, 1.0);
  EXPECT_TRUE(warningsOf(s).empty()) << dump(warningsOf(s));
  // The same run against thresholds it exceeds.
  RunSize big = r;
  big.memoryBytes = 6e9;
  big.availableBytes = 8e9;
  const auto w = checkWarnings(s, big, RunLimits{r.seconds / 2, r.outputBytes / 2, 0.5});
  EXPECT_EQ(ofKind(w, "run-time").size(), 1u) << dump(w);
  EXPECT_EQ(ofKind(w, "output-size").size(), 1u) << dump(w);
  ASSERT_EQ(ofKind(w, "memory").size(), 1u) << dump(w);
  EXPECT_CONTAINS(ofKind(w, "memory")[0].message, "75% of the 8 GB available");
  // A preroll of 1 s adds its 10 frames of 10 steps; motion_blur = 4 re-simulates 3/4 of every
  // shown interval and draws each frame 4 times.
  const std::string particle = "[[particle]]\nposition = [0.0, 1.0, 0.0]\n";
  const RunSize pre =
      estimateRunSize(sceneOf(particle,
                              "[scene]\nname = \"t\"\nduration = 2.0\nfps = 10\n"
                              "preroll = 1.0\n[solver]\nintegrator = \"symplectic-euler\"\n"
                              "dt = 0.01\n"));
  EXPECT_EQ(pre.frames, 21);
  EXPECT_DOUBLE_EQ(pre.steps, 300);
  const RunSize blurred = estimateRunSize(
      sceneOf(particle + "[render]\nmotion_blur = 4\n", head("symplectic-euler", 0.01, 2.0)));
  EXPECT_DOUBLE_EQ(blurred.steps, 350);         // 200 + 20 intervals x 10 steps x 3/4
  EXPECT_GT(blurred.seconds, 3.5 * r.seconds);  // the drawing dominates this one-particle run
  // A scene that is big by itself: a million particles for an hour at 60 fps.
  const SceneSpec huge = sceneOf("[[particles]]\ncount = 1000000\n",
                                 "[scene]\nname = \"t\"\nduration = 3600\nfps = 60\n");
  const auto hw = warningsOf(huge);
  EXPECT_EQ(ofKind(hw, "run-time").size(), 1u) << dump(hw);
  EXPECT_EQ(ofKind(hw, "output-size").size(), 1u) << dump(hw);
}

TEST(CheckCli, CheckPrintsTheRunSizeAndEachWarningAndStillExitsZero) {
  const auto dir = freshDir("check_warnings_cli");
  const std::string scene =
      writeFile(dir / "stiff.toml", head("symplectic-euler", 0.002) + springPair(1e4));
  const CliResult r = run("check " + scene);
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_CONTAINS(r.out, "  run        11 frames, 500 steps");
  EXPECT_CONTAINS(r.out, "  warning    stiffness: the culprit: [[spring]]");
  const std::string ok =
      writeFile(dir / "ok.toml", head("symplectic-euler", 0.0005) + springPair(1e4));
  EXPECT_CONTAINS(run("check " + ok).out, "  warnings   none");
}

// ---- the blow-up guard's hint ---------------------------------------------------------------

TEST(InstabilityHint, UnderImplicitEulerItNamesWhatIsExplicitAndDoesNotSuggestImplicitEuler) {
  const auto dir = freshDir("check_warnings_hint");
  const std::string wind =
      writeFile(dir / "wind.toml", head("implicit-euler", 0.05, 3.0) +
                                       "[[particle]]\nposition = [0.0, 1.0, 0.0]\nmass = 0.001\n"
                                       "[[force]]\ntype = \"wind\"\nvelocity = [1.0, 0.0, 0.0]\n"
                                       "k = 0.1\n");
  CliResult r = run("simulate " + wind + " -q");
  ASSERT_EQ(r.status, 3) << r.out;
  EXPECT_CONTAINS(r.out, "implicit-euler is in use but treats wind explicitly");
  EXPECT_EQ(r.out.find("integrator = \"implicit-euler\""), std::string::npos) << r.out;
  // A stiff spring under symplectic Euler: implicit Euler is the suggestion.
  const std::string stiff =
      writeFile(dir / "stiff.toml", head("symplectic-euler", 0.004, 3.0) + springPair(1e4) +
                                        "[[force]]\ntype = \"gravity\"\n");
  r = run("simulate " + stiff + " -q");
  ASSERT_EQ(r.status, 3) << r.out;
  EXPECT_CONTAINS(r.out, "or integrator = \"implicit-euler\" (it treats spring");
}
