// test_collisions.cpp — collisions against their invariants and closed forms: nothing ever
// ends on the wrong side (box of six planes, a sharp wedge, a sphere hit at 100 m/s),
// Coulomb friction at resting contact (sticking on a slope below the friction angle,
// sliding at g(sin θ − μ cos θ) above it, stopping distance v0²/(2 μ g) on flat ground).
#include <gtest/gtest.h>

#include <cmath>

#include "sim/forces/unary.h"
#include "sim/random.h"
#include "sim/world.h"

using namespace partsim;

namespace {

constexpr double kG = 9.81;

std::unique_ptr<World> makeWorld(double dt) {
  auto w = std::make_unique<World>();
  w->particles.addForce(std::make_unique<Gravity>(std::array<double, 3>{0, -kG, 0}));
  w->integrator = makeIntegrator("symplectic-euler");
  w->dt = dt;
  w->restSpeed = 2 * kG * dt;
  return w;
}

void addPlane(World& w, std::array<double, 3> p, std::array<double, 3> n, double kr, double mu) {
  w.colliders.push_back(std::make_unique<PlaneCollider>(p, n, ContactParams{kr, mu}));
}

std::size_t addParticle(World& w, std::array<double, 3> x, std::array<double, 3> v) {
  ParticleInit p;
  std::copy(x.begin(), x.end(), p.x);
  std::copy(v.begin(), v.end(), p.v);
  return w.particles.add(p);
}

}  // namespace

TEST(Collisions, ABoxOfSixPlanesKeepsEveryParticleInside) {
  auto w = makeWorld(1.0 / 300);
  const double h = 1.0;  // the box [-1, 1]^3
  for (int a = 0; a < 3; ++a)
    for (double s : {-1.0, 1.0}) {
      std::array<double, 3> p{0, 0, 0}, n{0, 0, 0};
      p[a] = s * h;
      n[a] = -s;
      addPlane(*w, p, n, 0.6, 0.05);
    }
  Pcg32 rng(3);
  for (int i = 0; i < 300; ++i)
    addParticle(*w, {rng.symmetric() * 0.9, rng.symmetric() * 0.9, rng.symmetric() * 0.9},
                {rng.symmetric() * 20, rng.symmetric() * 20, rng.symmetric() * 20});
  for (int step = 0; step < 3000; ++step) {  // 10 s
    w->step(w->dt);
    for (double c : w->particles.x) ASSERT_LE(std::abs(c), h) << "step " << step;
  }
  // Restitution below 1 and friction: by 10 s they all lie on the floor.
  for (std::size_t i = 0; i < w->particles.count(); ++i)
    EXPECT_NEAR(w->particles.x[3 * i + 1], -h, 1e-3);
}

TEST(Collisions, ASharpWedgeOfTwoPlanesIsNeverCrossed) {
  // Two planes meeting at the origin at 30° from the vertical each: a V-shaped trough.
  auto w = makeWorld(1.0 / 200);
  const double a = 30.0 * M_PI / 180.0;
  addPlane(*w, {0, 0, 0}, {std::cos(a), std::sin(a), 0}, 0.3, 0.0);
  addPlane(*w, {0, 0, 0}, {-std::cos(a), std::sin(a), 0}, 0.3, 0.0);
  Pcg32 rng(5);
  for (int i = 0; i < 100; ++i)
    addParticle(*w, {rng.symmetric() * 0.2, 2.0 + rng.uniform(), 0}, {rng.symmetric() * 5, 0, 0});
  for (int step = 0; step < 1000; ++step) {
    w->step(w->dt);
    for (const auto& c : w->colliders)
      for (std::size_t i = 0; i < w->particles.count(); ++i)
        ASSERT_GE(c->distance(&w->particles.x[3 * i]), -1e-9) << "step " << step;
  }
}

TEST(Collisions, AParticleAt100MetresPerSecondDoesNotPassThroughASphere) {
  auto w = makeWorld(0.01);  // one step moves it 1 m, five times the sphere's diameter
  w->colliders.push_back(std::make_unique<SphereCollider>(std::array<double, 3>{0, 0, 0}, 0.1,
                                                          ContactParams{0.5, 0.0}));
  addParticle(*w, {-3.0, 0.0, 0.0}, {100.0, 0.0, 0.0});
  for (int step = 0; step < 100; ++step) {
    w->step(w->dt);
    ASSERT_GE(w->colliders[0]->distance(w->particles.x.data()), -1e-9) << "step " << step;
    ASSERT_LT(w->particles.x[0], 0.0) << "passed through the sphere at step " << step;
  }
  EXPECT_LT(w->particles.v[0], 0.0);  // it bounced back
}

TEST(Collisions, StaticFrictionHoldsAParticleOnASlopeBelowTheFrictionAngle) {
  // tan 20° = 0.364 < mu = 0.5: it must stay put, neither sinking nor jittering, for 30 s.
  auto w = makeWorld(1.0 / 600);
  const double th = 20.0 * M_PI / 180.0;
  const std::array<double, 3> n{-std::sin(th), std::cos(th), 0};
  addPlane(*w, {0, 0, 0}, n, 0.3, 0.5);
  addParticle(*w, {0, 0, 0}, {0, 0, 0});
  for (int step = 0; step < 18000; ++step) {
    w->step(w->dt);
    const double* x = w->particles.x.data();
    const double* v = w->particles.v.data();
    ASSERT_GE(w->colliders[0]->distance(x), -1e-9);
    ASSERT_LT(std::sqrt(x[0] * x[0] + x[1] * x[1]), 1e-3) << "step " << step;
    ASSERT_LT(std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]), 0.01) << "step " << step;
  }
}

TEST(Collisions, KineticFrictionSlidesDownASteeperSlopeAtTheCoulombRate) {
  // tan 30° = 0.577 > mu = 0.2: it slides with a = g (sin θ − μ cos θ).
  auto w = makeWorld(1.0 / 1000);
  const double th = 30.0 * M_PI / 180.0, mu = 0.2;
  addPlane(*w, {0, 0, 0}, {-std::sin(th), std::cos(th), 0}, 0.0, mu);
  addParticle(*w, {0, 0, 0}, {0, 0, 0});
  w->advanceTo(1.0);
  const double a = kG * (std::sin(th) - mu * std::cos(th));
  const double* x = w->particles.x.data();
  const double slid = std::sqrt(x[0] * x[0] + x[1] * x[1]);
  EXPECT_NEAR(slid, 0.5 * a, 0.01 * 0.5 * a);
  EXPECT_LT(x[0], 0.0);  // downhill
}

TEST(Collisions, ASlidingParticleStopsAtTheCoulombDistance) {
  // On flat ground, mu g deceleration: it stops after v0² / (2 mu g).
  auto w = makeWorld(1.0 / 1000);
  const double mu = 0.4, v0 = 3.0;
  addPlane(*w, {0, 0, 0}, {0, 1, 0}, 0.0, mu);
  addParticle(*w, {0, 0, 0}, {v0, 0, 0});
  w->advanceTo(3.0);
  const double want = v0 * v0 / (2 * mu * kG);
  EXPECT_NEAR(w->particles.x[0], want, 0.02 * want);
  EXPECT_LT(std::abs(w->particles.v[0]), 1e-9);  // and it is at rest, not creeping
  EXPECT_NEAR(w->particles.x[1], 0.0, 1e-9);
}
