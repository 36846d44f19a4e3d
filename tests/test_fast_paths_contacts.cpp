// test_fast_paths_contacts.cpp — the particle contacts' AVX2 sweeps (sim/fast/contact_sweeps.h:
// the contact pass's warm start and sequential impulses and the position projection, four of one
// colour at a time) against the reference sweeps (one contact at a time): a box container
// with a sphere collider inside, two blocks of balls of different radii and masses placed
// overlapping (the projection before the first step separates them), a pinned ball, and two
// balls at the same centre (the projection's coincident-centres branch), dropped and piling
// up; with friction, and without. Positions, velocities and the stored impulses must be
// bit-identical on 1, 2 and 3 threads. A second scene throws balls fast at each other and at
// the walls (impacts: the collision pass, and the warm start of gaps its shifts moved).
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "contact_scene_text.h"
#include "core/fast_paths.h"
#include "core/parallel.h"
#include "sim/fast/contact_sweeps.h"
#include "test_helpers.h"

using namespace partsim;
using namespace contacttext;

namespace {

std::string block(int count, double lo, double hi, double r, double mass, double jitter = 1.0) {
  return "[[particles]]\ncount = " + std::to_string(count) + "\nmin = [-0.38, " + num(lo) +
         ", -0.38]\nmax = [0.38, " + num(hi) + ", 0.38]\nradius = " + num(r) +
         "\nmass = " + num(mass) + "\nvelocity_jitter = " + num(jitter) + "\n";
}

std::string pile(double mu) {
  return testutil::kHead + solver("symplectic-euler", 1.0 / 120) + collisions(0.3, mu) + kGravity +
         "[[collider]]\ntype = \"box\"\nmin = [-0.4, 0, -0.4]\nmax = [0.4, 1.5, 0.4]\n"
         "restitution = 0.2\nfriction = " +
         num(mu) +
         "\n[[collider]]\ntype = \"sphere\"\ncenter = [0.1, 0.25, 0]\nradius = 0.12\n"
         "restitution = 0.4\nfriction = " +
         num(0.5 * mu) + "\n" + ball({0.0, 0.5, 0.0}, {0, 0, 0}, 1.0, 0.05) + "pinned = true\n" +
         ball({0.25, 0.9, 0.2}, {0, 0, 0}, 0.05, 0.03) +
         ball({0.25, 0.9, 0.2}, {0, 0, 0}, 0.02, 0.025) + block(1800, 0.03, 0.9, 0.02, 0.01) +
         block(500, 0.4, 1.4, 0.035, 0.2);
}

// Impacts (the collision pass, and the impacts' shifts in the warm start's gaps): balls thrown
// fast at each other and at the walls of a bouncy box, heads-on pairs among them.
std::string thrown(double mu) {
  std::string text = testutil::kHead + solver("symplectic-euler", 1.0 / 120) + collisions(0.7, mu) +
                     "[[collider]]\ntype = \"box\"\nmin = [-0.4, 0, -0.4]\nmax = [0.4, 1.0, "
                     "0.4]\nrestitution = 0.8\nfriction = " +
                     num(mu) + "\n" + block(900, 0.05, 0.95, 0.02, 0.01, 6.0) +
                     block(200, 0.1, 0.9, 0.03, 0.05, 6.0);
  for (int k = 0; k < 8; ++k) {
    const double y = 0.1 + 0.1 * k, v = 3.0 + k;
    text += ball({-0.3, y, 0.01 * k}, {v, 0, 0}, 0.02, 0.025) +
            ball({0.3, y, 0.0}, {-v, 0, 0}, 0.03, 0.025);
  }
  return text;
}

struct PileRun {
  ParticleState state;
  long long contacts = 0;
};

PileRun run(const std::string& text, bool reference, int threads) {
  fast::useReferenceContactSweeps(reference);
  parallel::setThreads(threads);
  parallel::setGrainOverride(threads > 1 ? 64 : 0);
  auto w = testutil::worldOf(text);
  w->advanceTo(0.4);
  parallel::setGrainOverride(0);
  parallel::setThreads(1);
  fast::useReferenceContactSweeps(false);
  return {w->particles.particleState(), w->particleContacts->lastContacts};
}

template <typename T>
bool sameBits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

void expectSame(const PileRun& a, const PileRun& b, const std::string& what) {
  EXPECT_EQ(a.contacts, b.contacts) << what;
  EXPECT_TRUE(sameBits(a.state.x, b.state.x)) << what << ": positions differ";
  EXPECT_TRUE(sameBits(a.state.v, b.state.v)) << what << ": velocities differ";
  const auto &p = a.state.contactImpulses, &q = b.state.contactImpulses;
  ASSERT_EQ(p.size(), q.size()) << what;
  for (std::size_t k = 0; k < p.size(); ++k)
    ASSERT_TRUE(p[k].a == q[k].a && p[k].b == q[k].b &&
                std::memcmp(&p[k].normal, &q[k].normal, sizeof p[k].normal) == 0 &&
                std::memcmp(p[k].tangent, q[k].tangent, sizeof p[k].tangent) == 0)
        << what << ": stored impulse " << k << " differs";
}

// The reference on more threads and the AVX2 sweeps on 1, 2 and 3 against the reference on 1.
void expectAllSame(const std::string& text, const std::string& name, const PileRun& reference) {
  expectSame(reference, run(text, true, 3), name + ", reference on 3 threads");
  for (const int threads : {1, 2, 3})
    expectSame(reference, run(text, false, threads),
               name + ", AVX2 on " + std::to_string(threads) + " threads");
}

}  // namespace

TEST(FastPathContacts, AvxSweepsGiveTheReferenceBits) {
  fast::useReferenceContactSweeps(false);
  if (!fast::contactSweepsAvailable()) GTEST_SKIP() << "no AVX2 on this CPU";
  for (const double mu : {0.4, 0.0}) {
    const std::string text = pile(mu), name = "friction " + num(mu);
    const PileRun reference = run(text, true, 1);
    EXPECT_GT(reference.contacts, 2000) << name;  // a pile: many contacts, many colours
    EXPECT_GT(reference.state.contactImpulses.size(), 1000u) << name;
    expectAllSame(text, name, reference);
  }
}

TEST(FastPathContacts, AvxSweepsGiveTheReferenceBitsThroughImpacts) {
  fast::useReferenceContactSweeps(false);
  if (!fast::contactSweepsAvailable()) GTEST_SKIP() << "no AVX2 on this CPU";
  for (const double mu : {0.3, 0.0}) {
    const std::string text = thrown(mu), name = "thrown, friction " + num(mu);
    const PileRun reference = run(text, true, 1);
    EXPECT_GT(reference.contacts, 100) << name;
    expectAllSame(text, name, reference);
  }
}
