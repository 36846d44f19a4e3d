// The fast layer's resting-contact passes (sim/fast/resting_contact.h: the contact forces and
// the plane's response in branch-free loops) and the energy balance tracked block by block
// (World::balanceInBlocks) against the reference paths: a heap of particles falls onto a
// slightly tilted plane with friction, bounces, slides and comes to rest, most of it
// sticking. The states must be bit-identical on 1, 2 and 3 threads; the balance, summed in
// another order, must agree to rounding.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <string>

#include "core/fast_paths.h"
#include "core/parallel.h"
#include "scene/scene_spec.h"
#include "scene/world_builder.h"
#include "sim/fast/block_forces.h"
#include "sim/world.h"

namespace partsim {
namespace {

// 3000 particles dropped from 0.2–1 m with 1.5 m/s of jitter onto a plane tilted by
// atan(0.1) (friction 0.2 > 0.1: static friction can hold them), under gravity and drag.
std::string heapScene(const std::string& integrator, double friction,
                      const std::string& extraForce = "") {
  return "[scene]\nname = \"heap\"\nduration = 3.0\nfps = 10\nseed = 7\n"
         "[solver]\nintegrator = \"" +
         integrator +
         "\"\ndt = 0.01\n"
         "[[particles]]\ncount = 3000\nmin = [-0.5, 0.2, -0.5]\nmax = [0.5, 1.0, 0.5]\n"
         "velocity_jitter = 1.5\n"
         "[[force]]\ntype = \"gravity\"\n[[force]]\ntype = \"drag\"\nk = 0.01\n" +
         extraForce +
         "[[collider]]\ntype = \"plane\"\nnormal = [0.1, 1.0, 0.0]\nrestitution = 0.5\n"
         "friction = " +
         std::to_string(friction) + "\n";
}

struct HeapRun {
  ParticleState state;
  World::EnergyBalance balance;
};

// inPass: World::balanceInPass (where the blocks may, the balance's terms come from the loops
// of the step; false: from passes of their own).
HeapRun run(const std::string& text, bool fastPaths, int threads, bool inPass = true) {
  fast::setEnabled(fastPaths);
  parallel::setThreads(threads);
  parallel::setGrainOverride(threads > 1 ? 64 : 0);  // cut even this small system's loops
  const SceneSpec spec = parseSceneText(text, "heap.toml");
  auto world = buildWorld(spec);
  world->trackEnergyBalance();
  world->balanceInPass = inPass;
  for (int k = 1; k < spec.frameCount(); ++k) world->advanceTo(static_cast<double>(k) / spec.fps);
  EXPECT_EQ(world->balanceGatheredInPass(), fastPaths && inPass &&
                                                spec.integrator == "symplectic-euler" &&
                                                fast::fusedForcesOnly(world->particles));
  parallel::setGrainOverride(0);
  parallel::setThreads(1);
  fast::setEnabled(true);
  EXPECT_NE(world->energyBalance(), nullptr);
  return {world->particles.particleState(),
          world->energyBalance() ? *world->energyBalance() : World::EnergyBalance{}};
}

template <typename T>
bool sameBits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

void expectSameState(const ParticleState& a, const ParticleState& b, const std::string& what) {
  EXPECT_TRUE(sameBits(a.x, b.x)) << what << ": positions differ";
  EXPECT_TRUE(sameBits(a.v, b.v)) << what << ": velocities differ";
  EXPECT_TRUE(sameBits(a.resting, b.resting)) << what << ": resting flags differ";
  EXPECT_TRUE(sameBits(a.sticking, b.sticking)) << what << ": sticking flags differ";
  EXPECT_TRUE(sameBits(a.pressed, b.pressed)) << what << ": pressed flags differ";
  ASSERT_EQ(a.contact.size(), b.contact.size()) << what;
  EXPECT_EQ(std::memcmp(a.contact.data(), b.contact.data(),
                        a.contact.size() * sizeof(ParticleState::Contact)),
            0)
      << what << ": contact normals differ";
}

std::size_t countOf(const std::vector<std::uint8_t>& flags) {
  return static_cast<std::size_t>(std::count(flags.begin(), flags.end(), std::uint8_t{1}));
}

TEST(FastPathsResting, AHeapAtRestGivesTheReferenceBitsOnOneTwoAndThreeThreads) {
  for (const std::string method : {"symplectic-euler", "rk4"}) {
    const std::string text = heapScene(method, 0.2);
    const HeapRun reference = run(text, false, 1);
    // The scene does what the test is about: at the end nearly every particle rests on the
    // plane, most held by static friction (the slope is below the friction angle).
    const std::size_t n = reference.state.count();
    EXPECT_GT(countOf(reference.state.resting), n * 95 / 100) << method;
    EXPECT_GT(countOf(reference.state.sticking), n * 80 / 100) << method;
    for (int threads = 1; threads <= 3; ++threads) {
      const HeapRun fast = run(text, true, threads);
      const std::string what = method + " on " + std::to_string(threads) + " threads";
      expectSameState(fast.state, reference.state, what);
      // The balance's terms are sums over the blocks here, over the whole system there.
      const double scale = std::abs(reference.balance.work());
      EXPECT_NEAR(fast.balance.forceWork, reference.balance.forceWork, 1e-9 * scale) << what;
      EXPECT_NEAR(fast.balance.collisionWork, reference.balance.collisionWork, 1e-9 * scale)
          << what;
    }
  }
}

TEST(FastPathsResting, FrictionlessRestingContactGivesTheReferenceBits) {
  // Without friction nothing sticks: the particles slide down the slope, resting on it.
  const std::string text = heapScene("symplectic-euler", 0.0);
  const HeapRun reference = run(text, false, 1);
  EXPECT_GT(countOf(reference.state.resting), reference.state.count() / 2);
  EXPECT_EQ(countOf(reference.state.sticking), 0u);
  for (int threads = 1; threads <= 2; ++threads)
    expectSameState(run(text, true, threads).state, reference.state,
                    "frictionless on " + std::to_string(threads) + " threads");
}

TEST(FastPathsResting, ABalanceOverForcesWithoutAFusedFormMatchesTheReference) {
  // A weak vortex beside gravity and drag: the blocks evaluate the forces and their power
  // through each force's applyRange (no fused loop), the heap still settles and slides.
  const std::string text =
      heapScene("symplectic-euler", 0.2, "[[force]]\ntype = \"vortex\"\nstrength = 0.05\n");
  const HeapRun reference = run(text, false, 1);
  EXPECT_GT(countOf(reference.state.resting), reference.state.count() / 2);
  for (int threads = 1; threads <= 2; ++threads) {
    const HeapRun fast = run(text, true, threads);
    const std::string what = "vortex on " + std::to_string(threads) + " threads";
    expectSameState(fast.state, reference.state, what);
    const double scale = std::abs(reference.balance.work());
    EXPECT_NEAR(fast.balance.forceWork, reference.balance.forceWork, 1e-9 * scale) << what;
    EXPECT_NEAR(fast.balance.collisionWork, reference.balance.collisionWork, 1e-9 * scale) << what;
  }
}

// The heap of heapScene on a level plane of normal (-0.0, 1, 0) (the stuck velocity 0.0 n
// has a -0.0 component) with friction 0.5, run for 3 s, when every particle sticks at v = 0;
// then particle 0 is kicked and particle 200 lifted 1 cm, and the run goes on for 1 s.
// The state and balance at the kick and the state at the end, and how many block steps were
// skipped before the kick and after it.
struct KickedRun {
  HeapRun atKick;
  ParticleState end;
  long long skippedBefore = 0, skippedAfter = 0;
};

KickedRun runKicked(bool fastPaths, int threads, bool inPass = true) {
  std::string text = heapScene("symplectic-euler", 0.5);
  text.replace(text.find("normal = [0.1"), 13, "normal = [-0.0");
  text.replace(text.find("duration = 3.0"), 14, "duration = 4.0");
  fast::setEnabled(fastPaths);
  parallel::setThreads(threads);
  parallel::setGrainOverride(threads > 1 ? 64 : 0);
  const SceneSpec spec = parseSceneText(text, "heap.toml");
  auto world = buildWorld(spec);
  world->trackEnergyBalance();
  world->balanceInPass = inPass;
  KickedRun out;
  for (int k = 1; k < spec.frameCount(); ++k) {
    if (k == 31) {  // t = 3 s
      out.atKick = {world->particles.particleState(), *world->energyBalance()};
      out.skippedBefore = world->skippedBlocks();
      world->particles.v[0] += 0.3;
      world->particles.v[1] += 0.5;
      world->particles.x[3 * 200 + 1] += 0.01;
    }
    world->advanceTo(static_cast<double>(k) / spec.fps);
  }
  out.skippedAfter = world->skippedBlocks() - out.skippedBefore;
  parallel::setGrainOverride(0);
  parallel::setThreads(1);
  fast::setEnabled(true);
  out.end = world->particles.particleState();
  return out;
}

TEST(FastPathsResting, StuckBlocksAreSkippedAndAKickedOrLiftedParticleGivesTheReferenceBits) {
  const KickedRun reference = runKicked(false, 1);
  // The scene does what the test is about: at 3 s every particle sticks at v = 0.0 n,
  // so the blocks holding particles 0 and 200 are stuck when they are disturbed.
  const ParticleState& s = reference.atKick.state;
  EXPECT_EQ(countOf(s.sticking), s.count());
  EXPECT_EQ(countOf(s.resting), s.count());
  EXPECT_EQ(reference.skippedBefore, 0);  // the reference path skips nothing
  const double stuck[3] = {0.0 * -0.0, 0.0, 0.0};
  EXPECT_TRUE(std::signbit(stuck[0]));
  EXPECT_EQ(std::memcmp(&s.v[0], stuck, sizeof stuck), 0);
  for (int threads = 1; threads <= 3; ++threads) {
    const KickedRun fast = runKicked(true, threads);
    const std::string what = "kicked on " + std::to_string(threads) + " threads";
    expectSameState(fast.atKick.state, s, what + ", at the kick");
    expectSameState(fast.end, reference.end, what + ", at the end");
    // Skipped: most of the 24 blocks for most of the steps after the heap stuck.
    EXPECT_GT(fast.skippedBefore, 24 * 20) << what;
    EXPECT_GT(fast.skippedAfter, 24 * 50) << what;
    const World::EnergyBalance& b = reference.atKick.balance;
    const double scale = std::abs(b.work());
    EXPECT_NEAR(fast.atKick.balance.forceWork, b.forceWork, 1e-9 * scale) << what;
    EXPECT_NEAR(fast.atKick.balance.collisionWork, b.collisionWork, 1e-9 * scale) << what;
  }
  // The kick woke particle 0: it slid away from where it was stuck. (Particle 200 falls back
  // onto the plane; a fast path that skipped its block would have left it 1 cm up.)
  EXPECT_NE(reference.end.x[0], s.x[0]);
}

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void expectSameBalance(const World::EnergyBalance& a, const World::EnergyBalance& b,
                       const std::string& what) {
  EXPECT_TRUE(sameBits(a.forceWork, b.forceWork))
      << what << ": force work " << a.forceWork << " against " << b.forceWork;
  EXPECT_TRUE(sameBits(a.collisionWork, b.collisionWork))
      << what << ": collision work " << a.collisionWork << " against " << b.collisionWork;
}

TEST(FastPathsResting, TheBalanceGatheredInTheStepsLoopsHasTheBitsOfItsOwnPasses) {
  // The same sums in the same order, whether the plane's pass and the step's evaluation
  // gather them or BlockForces::power's passes do: a heap that lands, bounces, slides and
  // sticks (friction 0.2 on the tilted plane), and one without friction that slides.
  for (const double friction : {0.2, 0.0}) {
    const std::string text = heapScene("symplectic-euler", friction);
    const HeapRun own = run(text, true, 1, /*inPass=*/false);
    EXPECT_GT(countOf(own.state.resting), own.state.count() / 2);
    for (int threads = 1; threads <= 3; ++threads) {
      const HeapRun pass = run(text, true, threads);
      const std::string what =
          "friction " + std::to_string(friction) + " on " + std::to_string(threads) + " threads";
      expectSameState(pass.state, own.state, what);
      expectSameBalance(pass.balance, own.balance, what);
    }
  }
  // A heap stuck for most of 3 s, its blocks skipped: the balance at the kick. (After the
  // kick, an edit of v between two steps, the two read the first step's start power on
  // either side of the edit: the pass takes its contact part from the step's evaluation,
  // the passes of their own from the end of the step before; the balance does not count
  // such an edit either way.)
  const KickedRun own = runKicked(true, 1, /*inPass=*/false);
  for (int threads = 1; threads <= 3; ++threads) {
    const KickedRun pass = runKicked(true, threads);
    const std::string what = "kicked on " + std::to_string(threads) + " threads";
    expectSameState(pass.end, own.end, what);
    expectSameBalance(pass.atKick.balance, own.atKick.balance, what + ", at the kick");
    EXPECT_GT(pass.skippedBefore, 24 * 20) << what;  // stuck blocks skipped in the pass too
  }
}

}  // namespace
}  // namespace partsim
