// The particle contacts' run detection (sim/fast/swept_filter.h: the reach, the choice of
// partners and the swept test four candidates at a time) against the reference detection
// (one candidate at a time): random scenes of slow and fast particles of mixed radii, pinned
// ones, a cloth-like group whose own pairs are skipped, and colliders of every type, for a
// step and for h = 0 (separate()); the contacts must be the same, every field bit for bit, in
// the same order, on 1, 2 and 3 threads, with the AVX2 copy and with the plain C++ copy.
#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "core/parallel.h"
#include "sim/box_collider.h"
#include "sim/collider.h"
#include "sim/fast/swept_filter.h"
#include "sim/particle_contacts.h"
#include "sim/particle_system.h"
#include "sim/random.h"

namespace partsim {
namespace {

using Detected = ParticleContacts::Detected;
constexpr std::uint32_t kColliderBase = 0xFFFF0000u;

// n particles in [-1, 1]³ (and `far` more 40 m away: a sparse grid), radii 0.01–0.05 m; a
// quarter fast (up to 15 m/s: they cross several cells in 1/60 s), the rest slow (up to
// 0.3 m/s); one in 40 pinned.
ParticleSystem randomParticles(std::size_t n, std::size_t far, std::uint64_t seed) {
  ParticleSystem ps;
  Pcg32 rng(seed);
  for (std::size_t k = 0; k < n + far; ++k) {
    ParticleInit p;
    const double shift = k < n ? 0.0 : 40.0;
    for (double& x : p.x) x = rng.symmetric() + shift;
    const double speed = k % 4 == 0 ? 15.0 : 0.3;
    for (double& v : p.v) v = speed * rng.symmetric();
    p.radius = static_cast<float>(0.03 + 0.02 * rng.symmetric());
    p.pinned = k % 40 == 7;
    ps.add(p);
  }
  return ps;
}

struct Scene {
  ParticleSystem ps;
  std::vector<std::unique_ptr<Collider>> colliders;
  std::unique_ptr<ParticleContacts> contacts;
};

// Colliders of every type the particles meet: a ground plane, a sphere, a solid box, and a
// container box around them all (inside: its faces, edges and corners).
Scene randomScene(std::uint64_t seed) {
  Scene s{randomParticles(4000, 300, seed), {}, nullptr};
  const ContactParams surface{0.4, 0.3};
  s.colliders.push_back(std::make_unique<PlaneCollider>(
      std::array<double, 3>{0, -0.8, 0}, std::array<double, 3>{0.1, 1.0, 0.0}, surface));
  s.colliders.push_back(
      std::make_unique<SphereCollider>(std::array<double, 3>{0.4, 0.2, -0.3}, 0.3, surface));
  s.colliders.push_back(std::make_unique<BoxCollider>(std::array<double, 3>{-0.6, -0.2, 0.1},
                                                      std::array<double, 3>{-0.2, 0.3, 0.5}, false,
                                                      surface));
  s.colliders.push_back(std::make_unique<BoxCollider>(std::array<double, 3>{-1.02, -1.02, -1.02},
                                                      std::array<double, 3>{1.02, 1.02, 1.02}, true,
                                                      surface));
  s.contacts = std::make_unique<ParticleContacts>(ParticleContactParams{0.3, 0.5, 10});
  for (auto& c : s.colliders) s.contacts->addCollider(*c, surface);
  s.contacts->addGroup(100, 400);  // a cloth's particles: their own pairs are skipped
  s.contacts->addGroup(2000, 50);
  return s;
}

// Every field, bit for bit (std::bit_cast: −0 and 0 differ, a NaN equals itself).
bool sameBits(const Detected& a, const Detected& b) {
  const auto bits = [](double x) { return std::bit_cast<std::uint64_t>(x); };
  for (int d = 0; d < 3; ++d)
    if (bits(a.n[d]) != bits(b.n[d])) return false;
  return a.i == b.i && a.j == b.j && bits(a.gap) == bits(b.gap) && bits(a.toi) == bits(b.toi) &&
         bits(a.e) == bits(b.e) && bits(a.plane) == bits(b.plane) && a.keyA == b.keyA &&
         a.keyB == b.keyB && a.low == b.low && a.surface == b.surface;
}

struct Counts {
  std::size_t pairs = 0, colliderContacts = 0, fastPairs = 0;
};

// The reference's contacts, then the run detection's on 1, 2 and 3 threads: the same list.
// Returns what the reference found.
Counts expectReferenceBits(Scene& s, double h) {
  parallel::setThreads(1);
  s.contacts->useReferenceDetection(true);
  const std::vector<Detected> reference = s.contacts->detect(s.ps, s.ps.x.data(), h);
  s.contacts->useReferenceDetection(false);
  for (const int threads : {1, 2, 3}) {
    parallel::setThreads(threads);
    const std::vector<Detected> run = s.contacts->detect(s.ps, s.ps.x.data(), h);
    EXPECT_EQ(run.size(), reference.size()) << threads << " threads";
    std::size_t differ = 0;
    for (std::size_t q = 0; q < std::min(run.size(), reference.size()); ++q)
      differ += !sameBits(run[q], reference[q]);
    EXPECT_EQ(differ, 0u) << threads << " threads";
  }
  parallel::setThreads(1);
  Counts c;

  for (const Detected& d : reference) {
    const bool collider = d.i >= kColliderBase;
    c.colliderContacts += collider;
    c.pairs += !collider;
  }
  // Pairs that only the swept test finds: apart by more than the contact distance at the start.
  for (const Detected& d : reference) c.fastPairs += d.i < kColliderBase && d.gap > 0.1;
  return c;
}

TEST(FastPathDetection, RandomScenesGiveTheReferenceContacts) {
  for (const std::uint64_t seed : {3u, 11u}) {
    Scene s = randomScene(seed);
    const Counts step = expectReferenceBits(s, 1.0 / 60);
    // The scenes test something: many pairs, fast ones among them, and collider contacts.
    EXPECT_GT(step.pairs, 2000u);
    EXPECT_GT(step.fastPairs, 200u);
    EXPECT_GT(step.colliderContacts, 1000u);
    const Counts touching = expectReferenceBits(s, 0.0);
    EXPECT_GT(touching.pairs, 800u);
    EXPECT_EQ(touching.fastPairs, 0u);  // h = 0: only what touches now
  }
}

TEST(FastPathDetection, ThePlainCopyGivesTheReferenceContacts) {
  fast::usePortableSweptFilter(true);
  Scene s = randomScene(5);
  EXPECT_GT(expectReferenceBits(s, 1.0 / 60).pairs, 2000u);
  fast::usePortableSweptFilter(false);
}

// Pairs on a head-on course that touch (within the contact distance) only at the very end of
// the step, |d0| = (D + |dv|)(1 − 1e−4): slow with slow at the slow limit, fast with slow and
// fast with fast, the fast ones the scene's fastest, all of the largest radius — the pairs the
// run detection's tighter reach (ParticleContacts::findPairsRun) only just keeps.
TEST(FastPathDetection, PairsThatTouchAtTheEndOfTheStepAreFound) {
  constexpr double h = 1.0 / 60, r = 0.05, D = 1.05 * 2 * r;
  const double slow = 0.999 * 0.25 * r / h, fast = 3.0;  // speeds: h·slow just below dSlow
  const double speeds[3][2] = {{slow, slow}, {fast, slow}, {fast, fast}};
  ParticleSystem ps;
  Pcg32 rng(17);
  std::size_t pairs = 0;
  for (int rep = 0; rep < 40; ++rep)
    for (const auto& sp : speeds) {
      double u[3] = {rng.symmetric(), rng.symmetric(), rng.symmetric() + 1.5}, l = 0.0;
      for (double x : u) l += x * x;
      for (double& x : u) x /= std::sqrt(l);
      const double gap = (D + h * (sp[0] + sp[1])) * (1.0 - 1e-4);
      const auto cell = [&](std::size_t m) { return 3.0 * static_cast<double>(m % 10); };
      const double centre[3] = {cell(pairs), cell(pairs / 10), cell(pairs / 100)};
      for (int end = 0; end < 2; ++end) {
        ParticleInit p;
        const double side = end == 0 ? -0.5 : 0.5;
        for (int d = 0; d < 3; ++d) {
          p.x[d] = centre[d] + side * gap * u[d];
          p.v[d] = -side * 2.0 * sp[end] * u[d];  // towards the other
        }
        p.radius = static_cast<float>(r);
        ps.add(p);
      }
      ++pairs;
    }
  Scene s{std::move(ps), {}, nullptr};
  s.contacts = std::make_unique<ParticleContacts>(ParticleContactParams{0.3, 0.5, 10});
  const Counts c = expectReferenceBits(s, h);
  EXPECT_EQ(c.pairs, pairs);  // every pair touches in the step
}

}  // namespace
}  // namespace partsim
