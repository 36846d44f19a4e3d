// test_stability_substep.cpp — --substep-on-instability: a frame where the blow-up guard
// fires is retried from the state at its start (World::snapshot/restore) at halved steps.
// Invariants: a scene unstable at its dt exits 3 without the flag and completes with it;
// the retried run is bit-identical to the same scene run at the step the retries used
// (so the snapshot restored everything a step reads: particles, emitters and their random
// streams, contact state); a scene that never trips the guard gives the same trace with
// and without the flag; two retried runs are bit-identical.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>

#include "scene/scene_spec.h"
#include "scene/world_builder.h"
#include "sim/world.h"
#include "test_helpers.h"

using testutil::freshDir;
using testutil::readFile;
using testutil::run;
using testutil::writeFile;

namespace {

// A stiff oscillator (m = 1 kg, ks = 129600 N/m: ω = 360 rad/s) under symplectic Euler at
// 2 steps per frame of 1/60 s: ωh = 6, far beyond the explicit limit ωh < 2, so every frame
// at the scene's dt explodes past max_speed = 5 m/s (the true peak speed is ωA = 1.8 m/s);
// at dt/2 (ωh = 3) still unstable, at dt/4 (ωh = 1.5) stable. `extra` adds tables.
std::string stiffOscillator(const std::string& extra = "") {
  return R"([scene]
name = "osc"
duration = 2.0
fps = 30
[solver]
integrator = "symplectic-euler"
dt = 0.016666666666666666
max_speed = 5.0
[[particle]]
position = [0.0, 0.0, 0.0]
pinned = true
[[particle]]
position = [1.005, 0.0, 0.0]
mass = 1.0
[[spring]]
a = 0
b = 1
ks = 129600.0
kd = 0.0
rest = 1.0
)" + extra;
}

// An emitter beside the oscillator: emitted particles draw from the emitter's random
// stream at every step, so a retry that did not restore the stream would differ.
const std::string kEmitter = R"(
[[emitter]]
position = [0.0, 1.0, 0.0]
rate = 300.0
speed = 0.5
spread = 30.0
lifetime = 0.3
)";

}  // namespace

TEST(Substep, UnstableSceneExits3WithoutTheFlagAndMatchesTheSmallStepRunWithIt) {
  const auto dir = freshDir("substep_osc");
  const auto scene = writeFile(dir / "osc.toml", stiffOscillator());
  const auto without = run("simulate " + scene + " -q");
  EXPECT_EQ(without.status, 3) << without.out;
  EXPECT_CONTAINS(without.out, "unstable");

  const auto with = run("simulate " + scene + " -q --substep-on-instability --trace " +
                        (dir / "retried.csv").string());
  ASSERT_EQ(with.status, 0) << with.out;
  // Every one of the 60 frames trips the guard at dt and at dt/2 and completes at dt/4.
  EXPECT_CONTAINS(with.out, "substeps   60 frames retried: frame 1 at dt/4, frame 2 at dt/4");
  EXPECT_EQ(with.out.find("at dt/2,"), std::string::npos) << with.out;

  // The same scene at dt/4 throughout: the retried run must be bit-identical to it.
  const auto small = run("simulate " + scene + " -q --dt 0.0041666666666666666 --trace " +
                         (dir / "small.csv").string());
  ASSERT_EQ(small.status, 0) << small.out;
  const std::string a = readFile(dir / "retried.csv"), b = readFile(dir / "small.csv");
  ASSERT_GT(a.size(), 1000u);
  EXPECT_EQ(a, b);

  // And plausible: symplectic Euler at ωh = 1.5 keeps the amplitude (no growth): the
  // particle never leaves |x - 1| <= 2 A (A = 5 mm) and never exceeds max_speed.
  std::istringstream in(a);
  std::string line;
  std::getline(in, line);
  int rows = 0;
  while (std::getline(in, line)) {
    double t, id, x, y, z, vx, vy, vz;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &t, &id, &x, &y, &z, &vx,
                          &vy, &vz),
              8);
    if (id != 1) continue;
    ++rows;
    EXPECT_LE(std::abs(x - 1.0), 0.01) << "t = " << t;
    EXPECT_LE(std::abs(vx), 5.0) << "t = " << t;
  }
  EXPECT_EQ(rows, 61);
}

TEST(Substep, RetriesRestoreEmittersAndAreDeterministic) {
  const auto dir = freshDir("substep_emitter");
  const auto scene = writeFile(dir / "osc.toml", stiffOscillator(kEmitter));
  const std::string flag = " -q --substep-on-instability --trace ";
  const auto r1 = run("simulate " + scene + flag + (dir / "a.csv").string());
  const auto r2 = run("simulate " + scene + flag + (dir / "b.csv").string());
  ASSERT_EQ(r1.status, 0) << r1.out;
  ASSERT_EQ(r2.status, 0) << r2.out;
  EXPECT_CONTAINS(r1.out, "60 frames retried");
  const std::string a = readFile(dir / "a.csv");
  EXPECT_EQ(a, readFile(dir / "b.csv"));
  // The failed attempts emitted particles too; restored, the run equals the dt/4 run,
  // particle ids included (ids of the discarded attempts are not used).
  const auto small = run("simulate " + scene + " -q --dt 0.0041666666666666666 --trace " +
                         (dir / "small.csv").string());
  ASSERT_EQ(small.status, 0) << small.out;
  EXPECT_EQ(a, readFile(dir / "small.csv"));
}

TEST(Substep, AStableSceneGivesTheSameTraceWithAndWithoutTheFlag) {
  const auto dir = freshDir("substep_stable");
  // The same oscillator, 100 times softer (ωh = 0.6) with the emitter and a ground plane.
  std::string text = stiffOscillator(kEmitter + R"(
[[collider]]
type = "plane"
point = [0.0, -0.5, 0.0]
restitution = 0.5
friction = 0.2
)");
  text.replace(text.find("ks = 129600.0"), 13, "ks = 1296.0");
  const auto scene = writeFile(dir / "s.toml", text);
  const auto a = run("simulate " + scene + " -q --trace " + (dir / "a.csv").string());
  const auto b =
      run("simulate " + scene + " -q --substep-on-instability --trace " + (dir / "b.csv").string());
  ASSERT_EQ(a.status, 0) << a.out;
  ASSERT_EQ(b.status, 0) << b.out;
  EXPECT_CONTAINS(b.out, "substeps   0 frames retried");
  EXPECT_EQ(readFile(dir / "a.csv"), readFile(dir / "b.csv"));
}

TEST(Substep, GivesUpWithExit3AfterTheLastHalving) {
  // ks·h²/m so large that even dt/256 is unstable (ωh = 6·2^9 at dt, 12 at dt/256).
  const auto dir = freshDir("substep_giveup");
  std::string text = stiffOscillator();
  text.replace(text.find("ks = 129600.0"), 13, "ks = 4.0e11");
  const auto scene = writeFile(dir / "osc.toml", text);
  const auto r = run("simulate " + scene + " -q --substep-on-instability");
  EXPECT_EQ(r.status, 3) << r.out;
  EXPECT_CONTAINS(r.out, "still unstable after retrying the frame 8 times, down to dt/256");
}

// Library level: restore() puts back exactly the state snapshot() saw, so advancing again
// reproduces the first advance bit for bit (particles, emitted ids, contact state).
TEST(Substep, SnapshotRestoreReproducesTheAdvance) {
  auto w =
      testutil::worldOf(stiffOscillator(kEmitter + R"(
[[collider]]
type = "plane"
point = [0.0, -0.5, 0.0]
restitution = 0.2
friction = 0.5
)")
                            .replace(stiffOscillator().find("ks = 129600.0"), 13, "ks = 1296.0"));
  for (int k = 1; k <= 20; ++k) w->advanceTo(k / 30.0);
  const auto snap = w->snapshot();
  w->advanceTo(25 / 30.0);
  const std::vector<double> x = w->particles.x, v = w->particles.v;
  const std::vector<std::uint64_t> ids = w->particles.id;
  const std::vector<std::uint8_t> resting = w->particles.resting;
  const long long steps = w->steps();
  w->restore(*snap);
  EXPECT_EQ(w->particles.t, 20 / 30.0);
  w->advanceTo(25 / 30.0);
  EXPECT_EQ(w->particles.x, x);
  EXPECT_EQ(w->particles.v, v);
  EXPECT_EQ(w->particles.id, ids);
  EXPECT_EQ(w->particles.resting, resting);
  EXPECT_EQ(w->steps(), steps);
}
