// test_stability_contacts.cpp — hard cases of [collisions] particles = true
// (sim/particle_contacts.h): a stack of 10 balls stays stacked and still, 2000 balls poured into
// a box settle without overlap, an elastic gas keeps its momentum and never gains kinetic
// energy, and runs with emitters (removal shifts indices), a cloth and a block are bit-identical
// on 1, 2 and 3 threads and after a snapshot/restore; so are 20 000 balls, whose contact
// sweeps run in several tiles.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>

#include "contact_scene_text.h"
#include "core/parallel.h"
#include "sim/forces/unary.h"
#include "sim/random.h"
#include "sim/world.h"
#include "test_helpers.h"

using namespace partsim;
using testutil::kHead;
using testutil::worldOf;

namespace {

using namespace contacttext;

std::string head(const std::string& integrator, double dt, double e, double mu, int fps = 30) {
  return kHead + "fps = " + std::to_string(fps) + "\n" + solver(integrator, dt) + collisions(e, mu);
}

double speed(const ParticleState& s, std::size_t i) {
  const double* v = &s.v[3 * i];
  return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

bool sameBits(const ParticleState& a, const ParticleState& b) {
  if (a.x.size() != b.x.size() || a.contactImpulses.size() != b.contactImpulses.size())
    return false;
  bool same = std::memcmp(a.x.data(), b.x.data(), a.x.size() * sizeof(double)) == 0 &&
              std::memcmp(a.v.data(), b.v.data(), a.v.size() * sizeof(double)) == 0 && a.id == b.id;
  for (std::size_t k = 0; same && k < a.contactImpulses.size(); ++k) {
    const auto &p = a.contactImpulses[k], &q = b.contactImpulses[k];
    same = p.a == q.a && p.b == q.b && std::memcmp(&p.normal, &q.normal, 4 * sizeof(double)) == 0;
  }
  return same;
}

}  // namespace

// Ten balls stacked on the ground (placed 0.1 mm off the vertical at random): from 1 s to 6 s
// every ball is within 2 mm of its place and slower than 2 cm/s, at a millisecond step and at
// one step per 60 Hz frame.
TEST(StabilityContacts, AStackOfTenBallsStaysStackedAndStill) {
  const double r = 0.05;
  for (const double dt : {1e-3, 1.0 / 60}) {
    Pcg32 rng(7);
    std::string text = head("symplectic-euler", dt, 0.5, 0.5, 60) + kGravity +
                       plane(0.5, 0.5, {0, 0, 0}, {0, 1, 0});
    std::vector<V3> place;
    for (int k = 0; k < 10; ++k) {
      place.push_back({1e-4 * rng.symmetric(), r + 2 * r * k, 1e-4 * rng.symmetric()});
      text += ball(place.back(), {0, 0, 0}, 0.1, r);
    }
    auto w = worldOf(text);
    for (int f = 1; f <= 360; ++f) {
      w->advanceTo(f / 60.0);
      if (f < 60) continue;
      for (std::size_t k = 0; k < 10; ++k) {
        const double* x = &w->particles.x[3 * k];
        const double off = std::sqrt((x[0] - place[k][0]) * (x[0] - place[k][0]) +
                                     (x[1] - place[k][1]) * (x[1] - place[k][1]) +
                                     (x[2] - place[k][2]) * (x[2] - place[k][2]));
        ASSERT_LT(off, 2e-3) << "dt " << dt << " ball " << k << " t " << f / 60.0;
        ASSERT_LT(speed(w->particles, k), 0.02)
            << "dt " << dt << " ball " << k << " t " << f / 60.0;
      }
    }
  }
}

// 2000 balls (r = 2 cm) poured into a box of five planes: after 5 s no two overlap by more
// than 2 % of a radius, none is outside the box (beyond 2 % of a radius), and all are slower
// than 5 cm/s.
TEST(StabilityContacts, TwoThousandBallsPouredIntoABoxSettle) {
  const double r = 0.02, half = 0.3, e = 0.3, mu = 0.3;
  std::string text =
      head("symplectic-euler", 1.0 / 240, e, mu) + kGravity + plane(e, mu, {0, 0, 0}, {0, 1, 0}) +
      plane(e, mu, {-half, 0, 0}, {1, 0, 0}) + plane(e, mu, {half, 0, 0}, {-1, 0, 0}) +
      plane(e, mu, {0, 0, -half}, {0, 0, 1}) + plane(e, mu, {0, 0, half}, {0, 0, -1});
  Pcg32 rng(11);
  const double s = 2.25 * r;
  const int side = static_cast<int>((2 * half - 2 * r) / s);
  int count = 0;
  for (int y = 0; count < 2000; ++y)
    for (int z = 0; z < side && count < 2000; ++z)
      for (int x = 0; x < side && count < 2000; ++x, ++count)
        text +=
            ball({-half + r + s * (x + 0.5), 0.05 + s * y, -half + r + s * (z + 0.5)},
                 {0.5 * rng.symmetric(), 0.5 * rng.symmetric(), 0.5 * rng.symmetric()}, 0.01, r);
  auto w = worldOf(text);
  w->advanceTo(5.0);
  const ParticleState& p = w->particles;
  ASSERT_EQ(p.count(), 2000u);
  double worst = 0.0;
  for (std::size_t i = 0; i < p.count(); ++i) {
    for (std::size_t j = i + 1; j < p.count(); ++j) {
      double d2 = 0.0;
      for (int k = 0; k < 3; ++k)
        d2 += (p.x[3 * i + k] - p.x[3 * j + k]) * (p.x[3 * i + k] - p.x[3 * j + k]);
      worst = std::max(worst, 2 * r - std::sqrt(d2));
    }
    for (const auto& c : w->colliders)
      ASSERT_GE(c->distance(&p.x[3 * i]), r * (1 - 0.02)) << "ball " << i << " outside";
    ASSERT_LT(speed(p, i), 0.05) << "ball " << i;
  }
  EXPECT_LE(worst, 0.02 * r);
}

// An elastic gas (e = 1, no friction, no walls, no gravity): the total momentum stays within
// 1e-9 of Σ|p_i|, and the kinetic energy never exceeds the start's; the balls did collide.
TEST(StabilityContacts, AnElasticGasKeepsItsMomentumAndNeverGainsEnergy) {
  auto w = worldOf(head("symplectic-euler", 1e-3, 1.0, 0.0, 100) +
                   "[[particles]]\ncount = 800\nmin = [-0.5, -0.5, -0.5]\nmax = [0.5, 0.5, 0.5]\n"
                   "radius = 0.02\nmass = 0.01\nvelocity_jitter = 3.0\n");
  const ParticleState& p = w->particles;
  const auto momentum = [&] {
    V3 m{0, 0, 0};
    for (std::size_t i = 0; i < p.count(); ++i)
      for (int k = 0; k < 3; ++k) m[k] += p.mass[i] * p.v[3 * i + k];
    return m;
  };
  double scale = 0.0;
  for (std::size_t i = 0; i < p.count(); ++i) scale += p.mass[i] * speed(p, i);
  const V3 m0 = momentum();
  const double e0 = w->particles.kineticEnergy();
  for (int f = 1; f <= 200; ++f) {
    w->advanceTo(f / 100.0);
    const V3 m = momentum();
    for (int k = 0; k < 3; ++k) ASSERT_NEAR(m[k], m0[k], 1e-9 * scale) << "t " << f / 100.0;
    ASSERT_LE(w->particles.kineticEnergy(), e0 * (1 + 1e-12)) << "t " << f / 100.0;
  }
  EXPECT_GT(w->particleContacts->contacts, 100);
  // Elastic: most of the energy is still there (only impacts slower than rest_speed lose it).
  EXPECT_GT(w->particles.kineticEnergy(), 0.99 * e0);
}

namespace {
// A block poured into a box, an emitter whose particles die (removal shifts indices), and a
// ball dropped onto a pinned cloth: everything the stage treats.
const std::string kMixed =
    head("implicit-euler", 1.0 / 240, 0.4, 0.4) + kGravity + plane(0.4, 0.4, {0, 0, 0}, {0, 1, 0}) +
    plane(0.4, 0.4, {-0.6, 0, 0}, {1, 0, 0}) +
    "[[particles]]\ncount = 500\nmin = [-0.5, 0.05, -0.5]\nmax = [0.5, 0.6, 0.5]\nradius = 0.025\n"
    "velocity_jitter = 1.0\n"
    "[[emitter]]\nposition = [0.3, 0.2, 0]\nrate = 400\nlifetime = 0.15\nspeed = 3\nradius = 0.02\n"
    "[[cloth]]\norigin = [-0.5, 1.2, 0.5]\nresolution = [12, 12]\nradius = 0.03\npins = "
    "[\"corners\"]\n" +
    ball({0, 1.6, 0}, {0, 0, 0}, 0.05, 0.08);
}  // namespace

TEST(StabilityContacts, RunsAreBitIdenticalOnOneTwoAndThreeThreads) {
  ParticleState states[3];
  for (int threads = 1; threads <= 3; ++threads) {
    parallel::setThreads(threads);
    parallel::setGrainOverride(threads == 1 ? 0 : 64);
    auto w = worldOf(kMixed);
    w->advanceTo(0.6);
    states[threads - 1] = w->particles.particleState();
    EXPECT_GT(w->particleContacts->lastContacts, 300);
  }
  parallel::setThreads(1);
  parallel::setGrainOverride(0);
  EXPECT_GT(states[0].contactImpulses.size(), 100u);
  EXPECT_TRUE(sameBits(states[0], states[1])) << "2 threads differ";
  EXPECT_TRUE(sameBits(states[0], states[2])) << "3 threads differ";
}

// 20 000 balls in a lattice with random velocities over a ground plane: enough bodies for the
// sweeps to run in at least three tiles, so the even tiles run in parallel, then the odd ones.
// Five steps of 1/60 s on 1, 2 and 3 threads give the same bits.
TEST(StabilityContacts, ManyTilesAreBitIdenticalOnOneTwoAndThreeThreads) {
  const auto run = [](int threads) {
    parallel::setThreads(threads);
    World w;
    Pcg32 rng(3);
    const double r = 0.05, s = 2.2 * r;
    for (int i = 0; i < 20000; ++i) {
      ParticleInit p;
      const int a = i % 40, b = (i / 40) % 40, c = i / 1600;
      const double x[3] = {s * a, r + s * c, s * b};
      for (int d = 0; d < 3; ++d) {
        p.x[d] = x[d];
        p.v[d] = rng.symmetric();
      }
      p.mass = 1.0;
      p.radius = static_cast<float>(r);
      w.particles.add(p);
    }
    w.permanent = w.particles.count();
    w.particles.addForce(std::make_unique<Gravity>(std::array<double, 3>{0, -9.81, 0}));
    w.integrator = makeIntegrator("symplectic-euler");
    w.dt = 1.0 / 60;
    w.restSpeed = 2 * 9.81 / 60;
    w.particleContacts = std::make_unique<ParticleContacts>(ParticleContactParams{0.3, 0.5, 10});
    const std::array<double, 3> origin{0, 0, 0}, up{0, 1, 0};
    w.colliders.push_back(std::make_unique<PlaneCollider>(origin, up, ContactParams{0.3, 0.5}));
    w.particleContacts->addCollider(*w.colliders.back(), ContactParams{0.3, 0.5});
    for (int k = 0; k < 5; ++k) w.step(w.dt);
    EXPECT_GE(w.particleContacts->lastTiles, 3u);
    EXPECT_GT(w.particleContacts->lastContacts, 20000);
    return w.particles.particleState();
  };
  const ParticleState one = run(1), two = run(2), three = run(3);
  parallel::setThreads(1);
  EXPECT_GT(one.contactImpulses.size(), 10000u);
  EXPECT_TRUE(sameBits(one, two)) << "2 threads differ";
  EXPECT_TRUE(sameBits(one, three)) << "3 threads differ";
}

// The warm-start impulses are state: a run restored from a snapshot continues bit for bit.
// (Implicit Euler's own CG warm start is integrator scratch, not state: off here.)
TEST(StabilityContacts, ASnapshotRestoresTheWarmStart) {
  std::string text = kMixed;
  const std::string key = "integrator = \"implicit-euler\"\n";
  text.replace(text.find(key), key.size(), key + "cg_warm_start = false\n");
  auto w = worldOf(text);
  w->advanceTo(0.3);
  const auto snap = w->snapshot();
  ASSERT_FALSE(w->particles.contactImpulses.empty());
  w->advanceTo(0.5);
  const ParticleState first = w->particles.particleState();
  w->restore(*snap);
  w->advanceTo(0.5);
  EXPECT_TRUE(sameBits(first, w->particles.particleState()));
}
