// test_collisions.cpp — collisions against their invariants and closed forms: nothing ever
// ends on the wrong side (box of six planes, a sharp wedge, a sphere hit at 100 m/s),
// Coulomb friction at resting contact (sticking on a slope below the friction angle,
// sliding at g(sin θ − μ cos θ) above it, stopping distance v0²/(2 μ g) on flat ground); box
// colliders (the exact distance to faces, edges and corners and its gradient, a container's
// corners in one call, a solid step that a fast particle cannot pass, bounce heights k_r² h).
#include <gtest/gtest.h>

#include <cmath>

#include "sim/box_collider.h"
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

void addBox(World& w, std::array<double, 3> lo, std::array<double, 3> hi, bool inside, double kr,
            double mu) {
  w.colliders.push_back(std::make_unique<BoxCollider>(lo, hi, inside, ContactParams{kr, mu}));
}

std::size_t addParticle(World& w, std::array<double, 3> x, std::array<double, 3> v) {
  ParticleInit p;
  std::copy(x.begin(), x.end(), p.x);
  std::copy(v.begin(), v.end(), p.v);
  return w.particles.add(p);
}

// 300 particles thrown about at up to 20 m/s in the box [-1, 1]^3 of w's colliders: none
// ever leaves it, and (restitution below 1, friction) by 10 s they all lie on the floor.
void expectKeptInTheBox(World& w) {
  Pcg32 rng(3);
  for (int i = 0; i < 300; ++i)
    addParticle(w, {rng.symmetric() * 0.9, rng.symmetric() * 0.9, rng.symmetric() * 0.9},
                {rng.symmetric() * 20, rng.symmetric() * 20, rng.symmetric() * 20});
  for (int step = 0; step < 3000; ++step) {  // 10 s
    w.step(w.dt);
    for (double c : w.particles.x) ASSERT_LE(std::abs(c), 1.0) << "step " << step;
  }
  for (std::size_t i = 0; i < w.particles.count(); ++i)
    EXPECT_NEAR(w.particles.x[3 * i + 1], -1.0, 1e-3);
}

}  // namespace

TEST(Collisions, ABoxOfSixPlanesKeepsEveryParticleInside) {
  auto w = makeWorld(1.0 / 300);
  for (int a = 0; a < 3; ++a)
    for (double s : {-1.0, 1.0}) {
      std::array<double, 3> p{0, 0, 0}, n{0, 0, 0};
      p[a] = s;
      n[a] = -s;
      addPlane(*w, p, n, 0.6, 0.05);
    }
  expectKeptInTheBox(*w);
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

// ---- box colliders ------------------------------------------------------------------------

TEST(BoxCollider, DistanceIsTheEuclideanDistanceToFacesEdgesAndCorners) {
  const BoxCollider solid({0, 0, 0}, {1, 2, 3}, false, {});
  const BoxCollider tank({0, 0, 0}, {1, 2, 3}, true, {});
  struct Case {
    std::array<double, 3> p;
    double d;  // the solid box's distance, by hand
  };
  const Case cases[] = {
      {{2.0, 1.0, 1.0}, 1.0},             // beside a face
      {{-0.5, 1.0, 1.0}, 0.5},            // the opposite face
      {{2.0, 3.0, 1.0}, std::sqrt(2.0)},  // beside an edge: (1, 1, 0) away
      {{-3.0, -4.0, 1.5}, 5.0},           // another edge: (3, 4, 0)
      {{2.0, 4.0, 5.0}, 3.0},             // a corner: (1, 2, 2)
      {{0.5, 1.0, 1.5}, -0.5},            // inside: 0.5 to the x faces
      {{0.9, 1.9, 2.95}, -0.05},          // inside, nearest the far z face
      {{1.0, 0.5, 0.5}, 0.0},             // on a face
  };
  for (const Case& c : cases) {
    EXPECT_NEAR(solid.distance(c.p.data()), c.d, 1e-15) << c.p[0] << " " << c.p[1] << " " << c.p[2];
    EXPECT_NEAR(tank.distance(c.p.data()), -c.d, 1e-15);
  }
}

TEST(BoxCollider, NormalIsTheUnitGradientOfTheDistance) {
  // Central differences of distance() against normalAt() at random points inside and around
  // the box. Where the distance has a kink within the difference step (inside, where two
  // faces are equally near), the difference is not a unit vector: those points are skipped.
  for (const bool inside : {false, true}) {
    const BoxCollider box({-1, 0, -0.5}, {1, 0.5, 0.5}, inside, {});
    Pcg32 rng(11);
    int checked = 0;
    for (int t = 0; t < 4000; ++t) {
      const double p[3] = {rng.symmetric() * 2.5, rng.symmetric() * 1.5 + 0.25,
                           rng.symmetric() * 1.5};
      double n[3], g[3];
      box.normalAt(p, n);
      const double h = 1e-6;
      for (int k = 0; k < 3; ++k) {
        double a[3] = {p[0], p[1], p[2]}, b[3] = {p[0], p[1], p[2]};
        a[k] += h, b[k] -= h;
        g[k] = (box.distance(a) - box.distance(b)) / (2 * h);
      }
      const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      ASSERT_NEAR(len, 1.0, 1e-12);
      const double glen = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
      if (std::abs(glen - 1.0) > 1e-4) continue;  // a kink of the distance within h
      ++checked;
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(n[k], g[k], 1e-5) << "component " << k;
    }
    EXPECT_GT(checked, 3000) << "inside = " << inside;
  }
}

TEST(BoxCollider, AContainerPutsAParticleInACornerBackInOneCall) {
  // Heading out through a corner: one collide() call (no repeated passes) puts it back inside
  // against all three faces and turns its velocity around on each axis (restitution 1).
  World w;
  addBox(w, {-1, -1, -1}, {1, 1, 1}, true, 1.0, 0.0);
  addParticle(w, {1.2, -1.3, 1.1}, {3.0, -4.0, 2.0});
  const std::size_t moved = w.colliders[0]->collide(w.particles, nullptr, 1e-3);
  EXPECT_EQ(moved, 1u);
  EXPECT_EQ(w.colliders[0]->contacts, 3);
  const double* x = w.particles.x.data();
  EXPECT_EQ(x[0], 1.0);
  EXPECT_EQ(x[1], -1.0);
  EXPECT_EQ(x[2], 1.0);
  EXPECT_GE(w.colliders[0]->distance(x), 0.0);
  EXPECT_EQ(w.particles.v[0], -3.0);
  EXPECT_EQ(w.particles.v[1], 4.0);
  EXPECT_EQ(w.particles.v[2], -2.0);
}

TEST(BoxCollider, AContainerKeepsEveryParticleInside) {
  auto w = makeWorld(1.0 / 300);
  addBox(*w, {-1, -1, -1}, {1, 1, 1}, true, 0.6, 0.05);
  expectKeptInTheBox(*w);
}

TEST(BoxCollider, AFastParticleDoesNotPassThroughAThinStep) {
  // A 1 cm slab; at 100 m/s one step of 10 ms moves 1 m, a hundred times its thickness.
  // Head-on, slanted, and clipping an edge (both ends of the step's path outside the box).
  struct Shot {
    std::array<double, 3> x, v;
  };
  const Shot shots[] = {{{0.0, 3.0, 0.0}, {0.0, -100.0, 0.0}},
                        {{-2.0, 2.0, 0.3}, {60.0, -80.0, 0.0}},
                        {{-1.2, 0.02, 0.0}, {40.0, -3.0, 0.0}}};  // in at the front, out below
  for (const Shot& s : shots) {
    auto w = makeWorld(0.01);
    addBox(*w, {-1, 0, -1}, {1, 0.01, 1}, false, 0.5, 0.0);
    addParticle(*w, s.x, s.v);
    bool above = true;
    for (int step = 0; step < 100; ++step) {
      const double yBefore = w->particles.x[1];
      w->step(w->dt);
      const double* x = w->particles.x.data();
      ASSERT_GE(w->colliders[0]->distance(x), -1e-12) << "inside the step at step " << step;
      // It never gets from above the slab to below it within its extent.
      if (yBefore > 0.01 && x[1] < 0.0 && std::abs(x[0]) < 1.0 && std::abs(x[2]) < 1.0)
        above = false;
    }
    EXPECT_TRUE(above) << "passed through the step";
  }
}

TEST(BoxCollider, ABallDroppedOnASolidBoxReboundsToKr2TimesItsHeight) {
  // Dropped from h above the top face: impact at sqrt(2 g h), out at k_r times that, apex
  // k_r² h (to O(dt)); then it comes to rest on the top face, neither sinking nor jittering.
  const double kr = 0.6, h = 1.0, top = 0.5;
  auto w = makeWorld(1.0 / 2000);
  addBox(*w, {-0.5, 0.0, -0.5}, {0.5, top, 0.5}, false, kr, 0.3);
  addParticle(*w, {0.1, top + h, 0.2}, {0, 0, 0});
  double apex = 0.0;
  bool bounced = false;
  for (int step = 0; step < 2000; ++step) {  // 1 s: down in 0.45 s, up for 0.27 s
    w->step(w->dt);
    const double y = w->particles.x[1], vy = w->particles.v[1];
    if (vy > 0.0) bounced = true;
    if (bounced) apex = std::max(apex, y);
  }
  EXPECT_NEAR(apex - top, kr * kr * h, 0.01 * kr * kr * h);
  w->advanceTo(6.0);
  for (int step = 0; step < 1000; ++step) {
    w->step(w->dt);
    ASSERT_NEAR(w->particles.x[1], top, 1e-12) << "step " << step;
    ASSERT_EQ(w->particles.x[0], 0.1);
    ASSERT_EQ(w->particles.x[2], 0.2);
  }
}

TEST(BoxCollider, AParticleSlidesOffTheEdgeOfATableAndFallsToTheFloor) {
  // Frictionless, sliding at 1 m/s along the table top: it leaves the edge at x = 0.5 and
  // lands on the floor (a second collider) at x = 0.5 + 1 m/s · sqrt(2 · 0.8 m / g).
  auto w = makeWorld(1.0 / 1000);
  addBox(*w, {-0.5, 0.0, -0.5}, {0.5, 0.8, 0.5}, false, 0.0, 0.0);
  addPlane(*w, {0, 0, 0}, {0, 1, 0}, 0.0, 0.0);
  addParticle(*w, {0.0, 0.8, 0.0}, {1.0, 0.0, 0.0});
  double landedAt = 0.0;
  for (int step = 0; step < 2000 && landedAt == 0.0; ++step) {
    w->step(w->dt);
    if (w->particles.x[1] < 1e-9) landedAt = w->particles.x[0];
  }
  EXPECT_NEAR(landedAt, 0.5 + std::sqrt(2 * 0.8 / kG), 0.005);
}
// ---- friction with several contacts ------------------------------------------------------

namespace {

// A particle on the floor (y = 0) against a wall (x = 1, facing -x), sliding along the wall at
// v0 = 0.5 m/s under gravity g = (gx, -9.81, 0), friction mu on both: Coulomb's closed form
// is a deceleration mu (9.81 + gx): the floor's normal force m 9.81, plus the wall's m gx
// when gravity presses it into the wall (gx > 0). The wall as a plane after the floor, or
// both as faces of one container.
struct CornerSlide {
  double speedAt(double t) const { return std::max(0.0, v0 - mu * (kG + gx) * t); }
  double v0 = 0.5, mu = 0.2, gx = 0.0;
};

std::unique_ptr<World> cornerWorld(const CornerSlide& c, bool box) {
  auto w = std::make_unique<World>();
  w->particles.addForce(std::make_unique<Gravity>(std::array<double, 3>{c.gx, -kG, 0}));
  w->integrator = makeIntegrator("symplectic-euler");
  w->dt = 1.0 / 1000;
  w->restSpeed = 2 * kG * w->dt;
  if (box) {
    addBox(*w, {-1, 0, -1}, {1, 2, 1}, true, 0.3, c.mu);
  } else {
    addPlane(*w, {0, 0, 0}, {0, 1, 0}, 0.3, c.mu);
    addPlane(*w, {1, 0, 0}, {-1, 0, 0}, 0.3, c.mu);
  }
  addParticle(*w, {1, 0, 0}, {0, 0, c.v0});
  return w;
}

}  // namespace

TEST(Collisions, FrictionStopsAParticleSlidingAlongAWallOnTheFloor) {
  for (const double gx : {0.0, 4.9})  // resting against the wall, then pressed into it
    for (const bool box : {false, true}) {
      CornerSlide c;
      c.gx = gx;
      auto w = cornerWorld(c, box);
      const double stop = c.v0 / (c.mu * (kG + gx));
      for (const double t : {0.25 * stop, 0.5 * stop, 0.75 * stop}) {
        w->advanceTo(t);
        EXPECT_NEAR(w->particles.v[2], c.speedAt(t), 0.01 * c.v0)
            << "t = " << t << ", gx = " << gx << (box ? ", box" : ", planes");
      }
      w->advanceTo(stop + 0.05);
      const double* x = w->particles.x.data();
      EXPECT_LT(std::abs(w->particles.v[2]), 1e-9) << "still sliding, gx = " << gx;
      EXPECT_NEAR(x[2], c.v0 * c.v0 / (2 * c.mu * (kG + gx)), 0.02 * c.v0 * stop);
      EXPECT_NEAR(x[0], 1.0, 1e-9);  // against the wall
      EXPECT_NEAR(x[1], 0.0, 1e-9);  // on the floor
    }
}
