// test_fast_paths_contact_phases.cpp — the particle contacts' phases around the sweeps in parallel
// (sim/fast/contact_phases.cpp: colour(), the level schedule, the impulse store, the runs of
// stored impulses) against the reference's sequential ones (fast::setEnabled(false)): on 1, 2
// and 3 threads, every step's contacts in the same order with the same records, colours,
// tiles, schedule and runs (ParticleContacts::phaseDigest), and the same positions,
// velocities and stored impulses, bit for bit. Scenes with many contacts: a long box of balls
// (many tiles), balls on a cloth hanging by pinned corners above a pile on the ground (a cloth
// group, pinned particles, contacts connected to no collider), and balls pressed onto a
// pinned ball (more than 64 contacts on one body: colour 64).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "contact_scene_text.h"
#include "core/fast_paths.h"
#include "core/parallel.h"
#include "test_helpers.h"

using namespace partsim;
using testutil::kHead;
using testutil::worldOf;

namespace {

using namespace contacttext;

struct PhaseRun {
  std::vector<std::uint64_t> digests;  // per step
  ParticleState state;
  long long contacts = 0;
  std::size_t tiles = 0;
};

PhaseRun run(const std::string& text, bool fastPaths, int threads, int steps) {
  fast::setEnabled(fastPaths);
  parallel::setThreads(threads);
  parallel::setGrainOverride(threads > 1 ? 1 : 0);  // cut every loop into as many parts as it may
  auto w = worldOf(text);
  PhaseRun r;
  for (int k = 0; k < steps; ++k) {
    w->step(w->dt);
    r.digests.push_back(w->particleContacts->phaseDigest());
    r.tiles = std::max(r.tiles, w->particleContacts->lastTiles);
  }
  parallel::setGrainOverride(0);
  parallel::setThreads(1);
  fast::setEnabled(true);
  r.state = w->particles.particleState();
  r.contacts = w->particleContacts->contacts;
  return r;
}

template <typename T>
bool sameBits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

// The reference on one thread, then the fast phases on 1, 2 and 3 threads (on one thread
// they run the reference: fastPhases() in particle_contacts.cpp): the same bits.
PhaseRun expectReferenceBits(const std::string& text, int steps) {
  const PhaseRun reference = run(text, false, 1, steps);
  for (const int threads : {1, 2, 3}) {
    const PhaseRun r = run(text, true, threads, steps);
    for (int k = 0; k < steps; ++k)
      EXPECT_EQ(r.digests[k], reference.digests[k]) << threads << " threads, step " << k;
    EXPECT_TRUE(sameBits(r.state.x, reference.state.x)) << threads;
    EXPECT_TRUE(sameBits(r.state.v, reference.state.v)) << threads;
    static_assert(sizeof(ParticleState::ContactImpulse) == 48);  // no padding
    EXPECT_TRUE(sameBits(r.state.contactImpulses, reference.state.contactImpulses)) << threads;
  }
  return reference;
}

std::string block(int count, const V3& min, const V3& max, double r, double jitter) {
  return "[[particles]]\ncount = " + std::to_string(count) + "\nmin = " + vec(min) +
         "\nmax = " + vec(max) + "\nradius = " + num(r) + "\nvelocity_jitter = " + num(jitter) +
         "\n";
}

}  // namespace

// 6000 balls thrown about in a long box container (the grid's slices across it are small, so
// the sweeps have many tiles, and the tile-by-tile counts run in parallel).
TEST(FastPathsContactPhases, ALongBoxOfBallsGivesTheReferenceBitsOnOneTwoAndThreeThreads) {
  const std::string text =
      kHead + solver("symplectic-euler", 1.0 / 120) + collisions(0.4, 0.3) + kGravity +
      "[[collider]]\ntype = \"box\"\nmin = [-0.3, 0.0, -4.0]\nmax = [0.3, 0.8, 4.0]\n" +
      block(6000, {-0.27, 0.03, -3.9}, {0.27, 0.6, 3.9}, 0.03, 1.0);
  const PhaseRun r = expectReferenceBits(text, 30);
  EXPECT_GT(r.contacts, 30 * 5000);
  EXPECT_GE(r.tiles, 4u);
  EXPECT_FALSE(r.state.contactImpulses.empty());
}

// Balls dropped onto a cloth hanging by its pinned corners (one group: its own pairs skipped;
// what rests on it touches no collider, the schedule's unconnected group), among pinned
// balls, above a pile of balls on the ground.
TEST(FastPathsContactPhases, ClothPinsAndUnconnectedBallsGiveTheReferenceBits) {
  std::string pinned;
  for (int k = 0; k < 5; ++k)
    pinned += "[[particle]]\nposition = " + vec({-0.3 + 0.15 * k, 1.2, 0.0}) +
              "\nradius = 0.05\npinned = true\n";
  const std::string text =
      kHead + solver("implicit-euler", 1.0 / 240) + collisions(0.3, 0.4) + kGravity +
      plane(0.3, 0.4) + pinned +
      "[[cloth]]\norigin = [-0.5, 1.0, 0.5]\nresolution = [21, 21]\nradius = 0.03\n"
      "pins = [\"corners\"]\nks_structural = 2000\n" +
      block(800, {-0.45, 1.05, -0.45}, {0.45, 1.5, 0.45}, 0.025, 0.3) +
      block(1500, {-0.6, 0.02, -0.6}, {0.6, 0.4, 0.6}, 0.025, 0.5);
  const PhaseRun r = expectReferenceBits(text, 40);
  EXPECT_GT(r.contacts, 40 * 1000);
}

// 600 small balls pulled towards a pinned big ball (point attraction to its centre), most of
// them placed inside it and pushed out onto it before the first step, lie on it: it has more
// than 64 contacts, so its later contacts get colour 64 (the one sequential
// colour) in colour() and in the schedule.
TEST(FastPathsContactPhases, MoreThanSixtyFourContactsOnOneBallGiveTheReferenceBits) {
  const std::string text =
      kHead + solver("symplectic-euler", 1.0 / 240) + collisions(0.2, 0.3) +
      "[[force]]\ntype = \"point-attraction\"\ncenter = [0, 1, 0]\nk = 5.0\n" +
      "[[particle]]\nposition = [0, 1, 0]\nradius = 0.3\npinned = true\n" +
      "[[particles]]\ncount = 600\nshape = \"sphere\"\ncenter = [0, 1, 0]\nouter_radius = 0.36\n"
      "radius = 0.02\nvelocity_jitter = 0.2\n";
  const PhaseRun r = expectReferenceBits(text, 40);
  // At the end more than 64 small balls lie within 1 % of touching the big ball (particle 0,
  // centre (0, 1, 0)): its contacts in the steps before were more than 64.
  std::size_t touching = 0;
  const auto& x = r.state.x;
  for (std::size_t i = 1; i < x.size() / 3; ++i) {
    const double dx = x[3 * i], dy = x[3 * i + 1] - 1.0, dz = x[3 * i + 2];
    touching += std::sqrt(dx * dx + dy * dy + dz * dz) < 1.01 * (0.3 + 0.02);
  }
  EXPECT_GT(touching, 64u);
}
