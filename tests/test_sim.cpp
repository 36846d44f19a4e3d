// test_sim.cpp — the particle system against closed-form solutions and invariants:
// free fall, projectile with linear drag, the solver interface, pinned particles,
// ground collisions (no wrong side, restitution, resting contact), emitters.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>

#include "core/error.h"
#include "scene/world_builder.h"
#include "sim/fast/block_forces.h"
#include "sim/forces/spring.h"
#include "sim/forces/unary.h"
#include "sim/world.h"

using namespace partsim;

namespace {

std::unique_ptr<World> oneParticleWorld(const std::string& integrator, double x0[3], double v0[3],
                                        double m, double dragK) {
  auto w = std::make_unique<World>();
  ParticleInit p;
  std::copy(x0, x0 + 3, p.x);
  std::copy(v0, v0 + 3, p.v);
  p.mass = m;
  w->particles.add(p);
  w->particles.addForce(std::make_unique<Gravity>(std::array<double, 3>{0, -9.81, 0}));
  if (dragK > 0) w->particles.addForce(std::make_unique<ViscousDrag>(dragK));
  w->integrator = makeIntegrator(integrator);
  return w;
}

}  // namespace

TEST(SolverInterface, StateIsPositionsThenVelocitiesAndDerivIsVelocityThenAcceleration) {
  ParticleSystem ps;
  ParticleInit a;
  a.x[0] = 1, a.x[1] = 2, a.x[2] = 3;
  a.v[0] = 4, a.v[1] = 5, a.v[2] = 6;
  a.mass = 2.0;
  ps.add(a);
  ps.add(ParticleInit{});
  ps.addForce(std::make_unique<Gravity>(std::array<double, 3>{0, -10, 0}));
  ASSERT_EQ(ps.dim(), 12u);
  std::vector<double> s(12), d(12);
  ps.getState(s.data());
  EXPECT_EQ(s[0], 1);
  EXPECT_EQ(s[2], 3);
  EXPECT_EQ(s[6], 4);
  EXPECT_EQ(s[8], 6);
  ps.derivEval(d.data());
  EXPECT_EQ(d[0], 4);    // dx/dt = v
  EXPECT_EQ(d[7], -10);  // dv/dt = f/m = g for any mass
  EXPECT_EQ(d[10], -10);
  s[1] = 42;
  ps.setState(s.data(), 0.5);
  EXPECT_EQ(ps.x[1], 42);
  EXPECT_EQ(ps.t, 0.5);
}

// The fused force loop (fast::BlockForces::fusedAccel, and forces() for a range: gravity
// and drag, one or two of them, in either order) gives the bits of the force passes and the
// gather (and of the passes and the contact forces), and fusedAccel declines whatever it does
// not cover: three forces, a force without a fused form, a resting particle.
TEST(SolverInterface, FusedForceLoopEqualsTheForcePassesBitForBit) {
  using Make = std::function<std::unique_ptr<Force>()>;
  const Make gravity = [] {
    return std::make_unique<Gravity>(std::array<double, 3>{0.3, -9.81, -0.0});
  };
  const Make drag = [] { return std::make_unique<ViscousDrag>(0.37); };
  const std::vector<std::vector<Make>> lists = {
      {gravity}, {drag}, {gravity, drag}, {drag, gravity}, {gravity, gravity}, {drag, drag}};
  constexpr std::size_t n = 37;
  for (std::size_t l = 0; l < lists.size(); ++l) {
    ParticleSystem ps;
    for (std::size_t i = 0; i < n; ++i) {
      ParticleInit p;
      for (int k = 0; k < 3; ++k) {
        p.x[k] = std::sin(1.0 + static_cast<double>(3 * i + k));
        p.v[k] = 3.0 * std::cos(2.0 + static_cast<double>(7 * i + k));
      }
      p.v[0] = i == 5 ? -0.0 : p.v[0];
      p.mass = 0.01 + 0.1 * static_cast<double>(i % 7);
      p.pinned = i == 11;
      ps.add(p);
    }
    for (const auto& make : lists[l]) ps.addForce(make());
    const std::size_t b = 3, e = 31;  // a range that starts and ends inside the system
    const std::size_t n3 = 3 * (e - b);
    // The passes, written out: clear, each force's applyRange in order (then the contacts).
    const auto passes = [&](bool contacts) {
      std::vector<double> f(n3, 0.0);
      for (const auto& force : ps.forces())
        dynamic_cast<const PerParticleForce&>(*force).applyRange(ps, b, e, 0.0, f.data());
      if (contacts) ps.applyContactForces(b, e, f.data());
      return f;
    };
    const auto same = [](const std::vector<double>& p, const std::vector<double>& q) {
      return p.size() == q.size() &&
             std::memcmp(p.data(), q.data(), p.size() * sizeof(double)) == 0;
    };
    const std::vector<double> forces = passes(false);
    std::vector<double> accel(n3), fused(n3, 99.0), f(n3, 99.0);
    for (std::size_t i = b; i < e; ++i)
      for (int k = 0; k < 3; ++k) accel[3 * (i - b) + k] = forces[3 * (i - b) + k] * ps.invMass[i];
    std::vector<double> seconds(ps.forces().size());
    fast::BlockForces blockForces(ps);
    ASSERT_TRUE(blockForces.fusedAccel(b, e, fused.data(), seconds.data())) << l;
    EXPECT_TRUE(same(fused, accel)) << l;
    blockForces.forces(b, e, 0.0, f.data(), seconds.data());  // the fused loop, forces only
    EXPECT_TRUE(same(f, forces)) << l;
    // Resting particles in the range (one pressed into its surface, one pulled off it): the
    // contact forces need the forces first; computeForces adds them to the fused loop's.
    ps.contactsEnabled = true;
    for (const std::size_t i : {std::size_t{20}, std::size_t{24}}) {
      ps.resting[i] = 1;
      ps.contact[i].normal[1] = i == 20 ? 1.0f : -1.0f;
      ps.contact[i].friction = 0.3f;
    }
    EXPECT_FALSE(blockForces.fusedAccel(b, e, fused.data(), nullptr)) << l;
    EXPECT_TRUE(blockForces.fusedAccel(25, e, fused.data(), nullptr)) << l;
    blockForces.forces(b, e, 0.0, f.data(), nullptr);
    EXPECT_TRUE(same(f, passes(true))) << l;
  }
  ParticleSystem three;
  three.add(ParticleInit{});
  for (const auto& make : {gravity, drag, gravity}) three.addForce(make());
  std::vector<double> a(3);
  EXPECT_FALSE(fast::BlockForces(three).fusedAccel(0, 1, a.data(), nullptr));
  ParticleSystem spring;
  spring.add(ParticleInit{});
  spring.add(ParticleInit{});
  spring.addForce(gravity());
  spring.addForce(std::make_unique<DampedSprings>(std::vector<SpringDef>{{0, 1, 1.0, 1.0, 0.1}}));
  EXPECT_FALSE(fast::BlockForces(spring).fusedAccel(0, 1, a.data(), nullptr));
}

TEST(FreeFall, EveryIntegratorMatchesTheParabola) {
  // x(t) = x0 + v0 t + g t²/2. Second-order methods are exact on constant acceleration;
  // first-order ones are off by O(h).
  for (const std::string name : {"euler", "midpoint", "rk4", "symplectic-euler", "verlet"}) {
    double x0[3] = {0, 10, 0}, v0[3] = {1, 5, 0};
    auto w = oneParticleWorld(name, x0, v0, 1.0, 0.0);
    w->dt = 1e-3;
    w->advanceTo(1.0);
    const double y = 10 + 5 * 1.0 - 0.5 * 9.81;
    const bool exact = name == "midpoint" || name == "rk4" || name == "verlet";
    EXPECT_NEAR(w->particles.x[0], 1.0, 1e-12) << name;
    EXPECT_NEAR(w->particles.x[1], y, exact ? 1e-10 : 6e-3) << name;
    EXPECT_NEAR(w->particles.v[1], 5 - 9.81, 1e-10) << name;
  }
}

TEST(Drag, ProjectileWithLinearDragMatchesClosedForm) {
  // m v' = m g - k v:  v(t) = v_inf + (v0 - v_inf) e^{-t k/m},  v_inf = m g / k.
  const double m = 0.5, k = 0.8, T = 2.0;
  double x0[3] = {0, 0, 0}, v0[3] = {3, 12, -1};
  auto w = oneParticleWorld("rk4", x0, v0, m, k);
  w->dt = 1e-3;
  w->advanceTo(T);
  const double tau = m / k;
  const double g[3] = {0, -9.81, 0};
  for (int c = 0; c < 3; ++c) {
    const double vinf = g[c] * tau;
    const double v = vinf + (v0[c] - vinf) * std::exp(-T / tau);
    const double x = vinf * T + (v0[c] - vinf) * tau * (1 - std::exp(-T / tau));
    EXPECT_NEAR(w->particles.v[c], v, 1e-9) << c;
    EXPECT_NEAR(w->particles.x[c], x, 1e-9) << c;
  }
}

TEST(Pinned, APinnedParticleNeverMovesUnderAnyIntegrator) {
  ASSERT_GE(integratorNames().size(), 5u);
  for (const std::string& name : integratorNames()) {
    World w;
    ParticleInit p;
    p.x[1] = 3.0;
    p.v[0] = 5.0;  // an initial velocity does not move a pinned particle either
    p.pinned = true;
    w.particles.add(p);
    w.particles.addForce(std::make_unique<Gravity>(std::array<double, 3>{0, -9.81, 0}));
    w.integrator = makeIntegrator(name);
    w.dt = 0.01;
    w.advanceTo(1.0);
    EXPECT_EQ(w.particles.x[0], 0.0) << name;
    EXPECT_EQ(w.particles.x[1], 3.0) << name;
    EXPECT_EQ(w.particles.v[1], 0.0) << name;
  }
}

namespace {
std::unique_ptr<World> groundWorld(double restitution, double friction, double y0, double vy0) {
  double x0[3] = {0, y0, 0}, v0[3] = {0, vy0, 0};
  auto w = oneParticleWorld("symplectic-euler", x0, v0, 1.0, 0.0);
  w->colliders.push_back(std::make_unique<PlaneCollider>(std::array<double, 3>{0, 0, 0},
                                                         std::array<double, 3>{0, 1, 0},
                                                         ContactParams{restitution, friction}));
  w->dt = 1e-4;
  w->restSpeed = 2 * 9.81 * w->dt;
  return w;
}
}  // namespace

TEST(Collision, BounceApexFollowsRestitution) {
  // Dropped from h0, the n-th apex is k_r^{2n} h0.
  const double kr = 0.7, h0 = 2.0;
  auto w = groundWorld(kr, 0.0, h0, 0.0);
  std::vector<double> apex;
  double prevVy = 0.0;
  while (w->particles.t < 4.0 && apex.size() < 3) {
    w->step(w->dt);
    const double vy = w->particles.v[1];
    if (prevVy > 0 && vy <= 0) apex.push_back(w->particles.x[1]);
    prevVy = vy;
  }
  ASSERT_EQ(apex.size(), 3u);
  for (std::size_t n = 0; n < apex.size(); ++n)
    EXPECT_NEAR(apex[n], std::pow(kr, 2.0 * static_cast<double>(n + 1)) * h0, 0.01 * h0)
        << "apex " << n + 1;
}

TEST(Collision, FastParticleNeverEndsBelowThePlane) {
  auto w = groundWorld(0.5, 0.0, 0.5, -100.0);
  w->dt = 0.01;  // one step moves it 1 m: far past the plane
  for (int i = 0; i < 300; ++i) {
    w->step(w->dt);
    ASSERT_GE(w->particles.x[1], 0.0) << "step " << i;
  }
}

TEST(Collision, RestingParticleNeitherSinksNorJitters) {
  auto w = groundWorld(0.5, 0.2, 0.0, 0.0);
  w->dt = 1.0 / 600;
  w->restSpeed = 2 * 9.81 * w->dt;
  w->particles.x[0] = 0.0;
  for (int i = 0; i < 6000; ++i) {  // 10 s
    w->step(w->dt);
    ASSERT_GE(w->particles.x[1], 0.0);
    ASSERT_LT(w->particles.x[1], 1e-3) << "step " << i;
    const double* v = w->particles.v.data();
    ASSERT_LT(std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]), 0.01) << "step " << i;
  }
}

TEST(Guard, NonFiniteStateStopsWithExitThreeNamingParticleAndHint) {
  double x0[3] = {0, 1, 0}, v0[3] = {0, 0, 0};
  auto w = oneParticleWorld("euler", x0, v0, 1.0, 0.0);
  w->step(1e-3);  // a blow-up during the run (before any step it is the scene's initial state)
  w->particles.v[1] = std::nan("");
  try {
    w->checkStable();
    FAIL() << "expected UnstableError";
  } catch (const UnstableError& e) {
    EXPECT_EQ(e.exitCode(), 3);
    const std::string m = e.what();
    EXPECT_NE(m.find("particle 0"), std::string::npos) << m;
    EXPECT_NE(m.find("gravity"), std::string::npos) << m;
    EXPECT_NE(m.find("smaller dt"), std::string::npos) << m;
  }
  w->particles.v[1] = 2e4;  // finite but beyond max_speed
  EXPECT_THROW(w->checkStable(), UnstableError);
  w->particles.v[1] = 10.0;
  EXPECT_NO_THROW(w->checkStable());
}

TEST(Emitter, RateIdsOrderAndLifetime) {
  World w;
  EmitterParams p;
  p.rate = 1000;
  p.lifetime = 0.5;
  p.speed = 1.0;
  w.emitters.push_back(std::make_unique<Emitter>(p, 1, 2));
  w.integrator = makeIntegrator("euler");
  w.dt = 1e-3;
  w.advanceTo(0.3);
  EXPECT_NEAR(static_cast<double>(w.particles.count()), 300.0, 1.0);
  w.advanceTo(2.0);
  // Steady state: rate × lifetime alive.
  EXPECT_NEAR(static_cast<double>(w.particles.count()), 500.0, 2.0);
  // Ids strictly increasing (order kept by removal) and never reused.
  for (std::size_t i = 1; i < w.particles.count(); ++i)
    ASSERT_LT(w.particles.id[i - 1], w.particles.id[i]);
  EXPECT_GE(w.particles.id.front(), 1400u);  // the first 1.5 s of particles died
  EXPECT_EQ(w.particles.nextId, 2000u);
  for (double a : w.particles.age) EXPECT_LT(a, 0.5);
}

TEST(Emitter, DirectionsStayInsideTheCone) {
  World w;
  EmitterParams p;
  p.rate = 5000;
  p.spreadDeg = 10;
  p.speed = 3.0;
  p.direction = {0, 0, 1};
  w.emitters.push_back(std::make_unique<Emitter>(p, 9, 0));
  w.integrator = makeIntegrator("euler");
  w.dt = 0.01;
  w.advanceTo(0.2);
  ASSERT_GT(w.particles.count(), 900u);
  double minCos = 1.0;
  for (std::size_t i = 0; i < w.particles.count(); ++i) {
    const double* v = &w.particles.v[3 * i];
    minCos = std::min(minCos, v[2] / std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]));
  }
  EXPECT_GE(minCos, std::cos(10.0 * M_PI / 180.0) - 1e-12);
  EXPECT_LT(minCos, std::cos(9.0 * M_PI / 180.0));  // and the cone is actually filled
}

TEST(Removal, StableCompactionKeepsTheOrderOfTheLiving) {
  ParticleSystem ps;
  for (int i = 0; i < 6; ++i) {
    ParticleInit p;
    p.x[0] = i;
    ps.add(p);
  }
  ps.removeIf({1, 0, 1, 0, 0, 1});
  ASSERT_EQ(ps.count(), 3u);
  EXPECT_EQ(ps.id[0], 1u);
  EXPECT_EQ(ps.id[1], 3u);
  EXPECT_EQ(ps.id[2], 4u);
  EXPECT_EQ(ps.x[3], 3.0);
  EXPECT_EQ(ps.x.size(), 9u);
}

TEST(DampedOscillator, EveryIntegratorFollowsTheClosedForm) {
  // A particle on a damped spring to a pinned one, moving along x: u = |l| - r obeys
  // u'' = -(ks/m) u - (kd/m) u', so u(t) = A e^{-gamma t} (cos wd t + gamma/wd sin wd t).
  const double m = 0.5, ks = 20.0, kd = 0.4, r = 1.0, A = 0.3, T = 3.0;
  const double gamma = kd / (2 * m), wd = std::sqrt(ks / m - gamma * gamma);
  for (const std::string& name : integratorNames()) {
    World w;
    ParticleInit anchor;
    anchor.pinned = true;
    w.particles.add(anchor);
    ParticleInit bob;
    bob.x[0] = r + A;
    bob.mass = m;
    w.particles.add(bob);
    w.particles.addForce(
        std::make_unique<DampedSprings>(std::vector<SpringDef>{{0, 1, ks, kd, r}}));
    IntegratorOptions o;
    o.dt = 1e-3;
    o.tolerance = 1e-9;
    w.integrator = makeIntegrator(name, o);
    w.dt = 1e-3;
    double maxErr = 0.0;
    for (int k = 1; k <= 300; ++k) {
      const double t = k * T / 300;
      w.advanceTo(t);
      const double u =
          A * std::exp(-gamma * t) * (std::cos(wd * t) + gamma / wd * std::sin(wd * t));
      maxErr = std::max(maxErr, std::abs(w.particles.x[3] - r - u));
    }
    // First-order methods leave O(h) error, second-order O(h²), rk4 and dopri5 far less.
    const bool first = name == "euler" || name == "symplectic-euler" || name == "implicit-euler";
    const bool second = name == "midpoint" || name == "verlet";
    const double bound = first ? 0.02 * A : second ? 1e-4 * A : 1e-7 * A;
    EXPECT_LT(maxErr, bound) << name;
    EXPECT_GT(maxErr, 0.0) << name;
  }
}

TEST(Trails, HistoryFollowsEachParticleOldestFirstAndForgetsTheDead) {
  World w;
  EmitterParams p;
  p.rate = 100;
  p.lifetime = 0.25;
  p.speed = 2.0;
  p.direction = {1, 0, 0};
  p.spreadDeg = 0;
  w.emitters.push_back(std::make_unique<Emitter>(p, 1, 0));
  w.integrator = makeIntegrator("euler");
  w.dt = 0.01;
  w.trails = std::make_unique<TrailHistory>(4);
  Frame f;
  for (int k = 1; k <= 10; ++k) {
    w.advanceTo(k * 0.1);
    w.fillFrame(f);
  }
  ASSERT_EQ(f.trails.size(), 1u);
  const TrailDraw& t = f.trails[0];
  // Particles born in the last 0.25 s: those alive for >= 2 recorded frames have a trail.
  const std::size_t trails = t.offsets.size() - 1;
  EXPECT_GE(trails, 1u);
  EXPECT_LT(trails, w.particles.count() + 1);
  for (std::size_t k = 0; k < trails; ++k) {
    const std::uint32_t a = t.offsets[k], b = t.offsets[k + 1];
    ASSERT_GE(b - a, 2u);
    ASSERT_LE(b - a, 4u);
    for (std::uint32_t j = a + 1; j < b; ++j)  // moving along +x: oldest point first
      EXPECT_LT(t.points[3 * (j - 1)], t.points[3 * j]);
  }
  EXPECT_EQ(t.colors.size(), t.points.size());
  // Without trails the frame carries none.
  World plain;
  plain.integrator = makeIntegrator("euler");
  plain.fillFrame(f);
  EXPECT_TRUE(f.trails.empty());
}
