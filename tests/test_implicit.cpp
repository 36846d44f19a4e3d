// test_implicit.cpp — implicit-euler (Baraff & Witkin 1998) and the force Jacobians it
// uses: first-order convergence on closed-form problems (spring, damped spring, drag),
// stability on a stiff spring where explicit methods blow up, pinned particles, CG
// statistics, Jacobian products against finite differences, the |l| -> 0 spring, and
// the [solver] keys cg_tolerance / cg_max_iterations.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/error.h"
#include "scene/scene_spec.h"
#include "scene/world_builder.h"
#include "sim/collider.h"
#include "sim/forces/spring.h"
#include "sim/forces/unary.h"
#include "sim/world.h"
#include "solvers/implicit_euler.h"

using namespace partsim;

namespace {

constexpr double kPi = std::numbers::pi;

ParticleInit particle(double x, double y, double z, double m = 1.0, bool pinned = false) {
  ParticleInit p;
  p.x[0] = x, p.x[1] = y, p.x[2] = z;
  p.mass = m;
  p.pinned = pinned;
  return p;
}

// A pinned anchor at the origin and a particle of mass m at (rest + u0, 0, 0), joined by
// one spring: the particle's displacement u obeys m u'' = -ks u - kd u' along x.
std::unique_ptr<World> springWorld(const std::string& integrator, double m, double ks, double kd,
                                   double rest, double u0, const IntegratorOptions& o = {}) {
  auto w = std::make_unique<World>();
  w->particles.add(particle(0, 0, 0, 1.0, true));
  w->particles.add(particle(rest + u0, 0, 0, m));
  w->particles.addForce(
      std::make_unique<DampedSprings>(std::vector<SpringDef>{{0, 1, ks, kd, rest}}));
  w->integrator = makeIntegrator(integrator, o);
  return w;
}

const ImplicitEuler& implicitOf(const World& w) {
  const auto* ie = dynamic_cast<const ImplicitEuler*>(w.integrator.get());
  EXPECT_NE(ie, nullptr);
  return *ie;
}

// Max over the run of |x(t) - exact(t)| for particle `p`, stepping [0, T] with n steps.
template <typename Exact>
double maxError(World& w, std::size_t p, double T, int n, Exact exact) {
  const double h = T / n;
  double worst = 0.0;
  for (int i = 1; i <= n; ++i) {
    w.step(h);
    const std::array<double, 3> e = exact(i * h);
    double d2 = 0.0;
    for (int k = 0; k < 3; ++k) d2 += std::pow(w.particles.x[3 * p + k] - e[k], 2);
    worst = std::max(worst, std::sqrt(d2));
  }
  return worst;
}

// Errors at n, 2n, 4n steps and the two measured orders log2(e_k / e_{k+1}).
template <typename Make, typename Exact>
void expectFirstOrder(Make make, std::size_t p, double T, int n, Exact exact) {
  double e[3];
  for (int k = 0; k < 3; ++k) {
    auto w = make();
    e[k] = maxError(*w, p, T, n << k, exact);
  }
  const double o1 = std::log2(e[0] / e[1]), o2 = std::log2(e[1] / e[2]);
  std::printf("    errors %.4g %.4g %.4g, orders %.4f %.4f\n", e[0], e[1], e[2], o1, o2);
  EXPECT_GE(o1, 0.85);
  EXPECT_LE(o1, 1.15);
  EXPECT_GE(o2, 0.85);
  EXPECT_LE(o2, 1.15);
}

}  // namespace

TEST(ImplicitEuler, HarmonicOscillatorConvergesAtOrderOne) {
  // u(t) = A cos(ωt), ω = sqrt(ks/m) = 2π: two periods.
  const double m = 1.0, ks = 4 * kPi * kPi, rest = 1.0, A = 0.1, w0 = std::sqrt(ks / m);
  expectFirstOrder([&] { return springWorld("implicit-euler", m, ks, 0.0, rest, A); }, 1, 2.0, 1000,
                   [&](double t) {
                     return std::array<double, 3>{rest + A * std::cos(w0 * t), 0, 0};
                   });
}

TEST(ImplicitEuler, DampedOscillatorConvergesAtOrderOne) {
  // Underdamped: u = A e^{-ζω t} (cos ω_d t + ζω/ω_d sin ω_d t), u(0) = A, u'(0) = 0.
  const double m = 0.5, ks = 20.0, kd = 0.6, rest = 0.7, A = 0.2;
  const double w0 = std::sqrt(ks / m), zeta = kd / (2 * std::sqrt(ks * m));
  const double wd = w0 * std::sqrt(1 - zeta * zeta);
  ASSERT_LT(zeta, 1.0);
  expectFirstOrder([&] { return springWorld("implicit-euler", m, ks, kd, rest, A); }, 1, 3.0, 1000,
                   [&](double t) {
                     const double u = A * std::exp(-zeta * w0 * t) *
                                      (std::cos(wd * t) + zeta * w0 / wd * std::sin(wd * t));
                     return std::array<double, 3>{rest + u, 0, 0};
                   });
}

TEST(ImplicitEuler, LinearDragWithGravityConvergesAtOrderOne) {
  // m v' = m g - k v: v = v_inf + (v0 - v_inf) e^{-kt/m}, x = x0 + v_inf t + (v0 - v_inf)
  // (m/k)(1 - e^{-kt/m}), v_inf = m g / k.
  const double m = 0.5, k = 0.8;
  const std::array<double, 3> g{0, -9.81, 0}, v0{3, 12, -1};
  auto make = [&] {
    auto w = std::make_unique<World>();
    ParticleInit p = particle(0, 0, 0, m);
    std::copy(v0.begin(), v0.end(), p.v);
    w->particles.add(p);
    w->particles.addForce(std::make_unique<Gravity>(g));
    w->particles.addForce(std::make_unique<ViscousDrag>(k));
    w->integrator = makeIntegrator("implicit-euler");
    return w;
  };
  expectFirstOrder(make, 0, 2.0, 200, [&](double t) {
    std::array<double, 3> x{};
    const double decay = m / k * (1 - std::exp(-k * t / m));
    for (int c = 0; c < 3; ++c) {
      const double vInf = m * g[static_cast<std::size_t>(c)] / k;
      x[static_cast<std::size_t>(c)] = vInf * t + (v0[static_cast<std::size_t>(c)] - vInf) * decay;
    }
    return x;
  });
}

TEST(ImplicitEuler, StiffSpringStaysBoundedWhereExplicitMethodsBlowUp) {
  // ks h²/m = 1e4 (ω h = 100): far outside every explicit method's stability region.
  const double m = 1.0, ks = 1e8, h = 1e-2, A = 0.1;
  ASSERT_EQ(ks * h * h / m, 1e4);
  {
    auto w = springWorld("implicit-euler", m, ks, 0.0, 1.0, A);
    const double e0 = w->energy();
    double prev = e0;
    for (int i = 0; i < 2000; ++i) {
      w->step(h);
      const double e = w->energy();
      ASSERT_TRUE(std::isfinite(e)) << "step " << i;
      ASSERT_LE(e, e0 * (1 + 1e-12)) << "step " << i;
      ASSERT_LE(e, prev * (1 + 1e-12)) << "step " << i;  // backward Euler only dissipates
      prev = e;
      ASSERT_NO_THROW(w->checkStable()) << "step " << i;
    }
    EXPECT_LT(w->energy(), 1e-3 * e0);  // and it damps the stiff mode away
    EXPECT_EQ(implicitOf(*w).cgUnconverged(), 0);
  }
  for (const std::string name : {"euler", "rk4"}) {
    auto w = springWorld(name, m, ks, 0.0, 1.0, A);
    EXPECT_THROW(
        {
          for (int i = 0; i < 1000; ++i) {
            w->step(h);
            w->checkStable();
          }
        },
        UnstableError)
        << name;
  }
}

TEST(ImplicitEuler, StiffSwingingSpringUnderGravityStaysBounded) {
  // Nonlinear: a stiff spring pendulum swinging under gravity, so the transverse (P) part
  // of the Jacobian matters. The energy must not grow (beyond round-off) at ks h²/m = 1e4.
  auto w = std::make_unique<World>();
  w->particles.add(particle(0, 0, 0, 1.0, true));
  ParticleInit p = particle(1.0, 0.05, 0.0, 1.0);
  p.v[2] = 1.0;
  w->particles.add(p);
  w->particles.addForce(
      std::make_unique<DampedSprings>(std::vector<SpringDef>{{0, 1, 1e8, 10.0, 1.0}}));
  w->particles.addForce(std::make_unique<Gravity>(std::array<double, 3>{0, -9.81, 0}));
  w->integrator = makeIntegrator("implicit-euler");
  const double e0 = w->energy();
  for (int i = 0; i < 1000; ++i) {
    w->step(1e-2);
    ASSERT_NO_THROW(w->checkStable()) << "step " << i;
    ASSERT_LE(w->energy(), e0 + 1e-9 * std::abs(e0) + 1e-9) << "step " << i;
  }
  // Still on its (nearly rigid) rod of length 1.
  const double* x = &w->particles.x[3];
  EXPECT_NEAR(std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]), 1.0, 1e-5);
}

TEST(ImplicitEuler, PinnedParticlesNeverMove) {
  // A chain hanging between two pinned ends, with gravity and drag: the ends stay exactly.
  auto w = std::make_unique<World>();
  const int n = 12;
  std::vector<SpringDef> springs;
  for (int i = 0; i < n; ++i) {
    const bool pinned = i == 0 || i == n - 1;
    w->particles.add(particle(0.1 * i, 1.0 + 0.01 * (i % 3), 0.02 * i, 0.05, pinned));
    if (i > 0)
      springs.push_back(
          {static_cast<std::size_t>(i - 1), static_cast<std::size_t>(i), 500, 0.5, 0.08});
  }
  w->particles.addForce(std::make_unique<DampedSprings>(springs));
  w->particles.addForce(std::make_unique<Gravity>(std::array<double, 3>{0, -9.81, 0}));
  w->particles.addForce(std::make_unique<ViscousDrag>(0.01));
  w->integrator = makeIntegrator("implicit-euler");
  const std::vector<double> x0 = w->particles.x;
  for (int i = 0; i < 500; ++i) w->step(1.0 / 60);
  for (std::size_t i : {std::size_t{0}, std::size_t{n - 1}})
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(w->particles.x[3 * i + k], x0[3 * i + k]) << "particle " << i;
      EXPECT_EQ(w->particles.v[3 * i + k], 0.0) << "particle " << i;
    }
  EXPECT_NE(w->particles.x[3 * 5 + 1], x0[3 * 5 + 1]);  // the free ones did move
}

TEST(ImplicitEuler, ConjugateGradientsConvergeOnAChainOf50Springs) {
  auto build = [](int cap) {
    auto w = std::make_unique<World>();
    std::vector<SpringDef> springs;
    for (int i = 0; i <= 50; ++i) {
      // Horizontal and stretched 5 % (so the transverse stiffness is not zero), zig-zag in z.
      w->particles.add(particle(0.021 * i, 1.0, 0.002 * (i % 2), 0.01, i == 0));
      if (i > 0)
        springs.push_back(
            {static_cast<std::size_t>(i - 1), static_cast<std::size_t>(i), 1e4, 0.1, 0.02});
    }
    w->particles.addForce(std::make_unique<DampedSprings>(springs));
    w->particles.addForce(std::make_unique<Gravity>(std::array<double, 3>{0, -9.81, 0}));
    IntegratorOptions o;
    o.cgMaxIterations = cap;
    w->integrator = makeIntegrator("implicit-euler", o);
    return w;
  };
  auto w = build(200);
  const ImplicitEuler& ie = implicitOf(*w);
  w->step(1e-3);
  EXPECT_GT(ie.cgIterations(), 0);
  EXPECT_LE(ie.cgIterations(), 200);
  for (int i = 0; i < 199; ++i) w->step(1e-3);
  EXPECT_EQ(ie.cgSolves(), 200);
  EXPECT_EQ(ie.cgUnconverged(), 0);
  EXPECT_GT(ie.cgMostIterations(), 0);
  EXPECT_LE(ie.cgMostIterations(), 200);
  EXPECT_NO_THROW(w->checkStable());
  std::printf("    %s\n", ie.statistics().c_str());
  // The summary line carries the statistics.
  const auto t = w->effectTimings();
  ASSERT_FALSE(t.empty());
  EXPECT_NE(t[0].name.find("CG "), std::string::npos) << t[0].name;
  EXPECT_EQ(t[0].name.find("WARNING"), std::string::npos) << t[0].name;

  // With a cap of 2 iterations the solves stop short: counted and reported, not thrown.
  auto capped = build(2);
  for (int i = 0; i < 10; ++i) ASSERT_NO_THROW(capped->step(1e-3));
  EXPECT_EQ(implicitOf(*capped).cgUnconverged(), 10);
  EXPECT_EQ(implicitOf(*capped).cgIterations(), 20);
  EXPECT_NE(capped->effectTimings()[0].name.find("WARNING: 10 solves"), std::string::npos)
      << capped->effectTimings()[0].name;
}

namespace {

// Springs among 4 particles in a general position: stretched, compressed, with damping.
struct JacobianFixture {
  ParticleSystem ps;
  std::unique_ptr<DampedSprings> springs;
  JacobianFixture() {
    const double xs[4][3] = {{0, 0, 0}, {1.1, 0.2, -0.3}, {0.4, 0.9, 0.5}, {-0.3, 0.6, 1.2}};
    const double vs[4][3] = {{0.3, -0.2, 0.1}, {-1.0, 0.5, 0.7}, {0.2, 0.8, -0.6}, {0, -0.4, 0.9}};
    for (int i = 0; i < 4; ++i) {
      ParticleInit p = particle(xs[i][0], xs[i][1], xs[i][2], 0.5 + i);
      std::copy(vs[i], vs[i] + 3, p.v);
      ps.add(p);
    }
    springs = std::make_unique<DampedSprings>(
        std::vector<SpringDef>{{0, 1, 50.0, 2.0, 0.8},    // stretched
                               {1, 2, 30.0, 1.5, 2.5},    // compressed
                               {2, 3, 80.0, 0.7, 0.9},    // compressed a little
                               {0, 3, 10.0, 3.0, 1.0}});  // nearly at rest length
  }
  std::vector<double> force() {
    std::fill(ps.f.begin(), ps.f.end(), 0.0);
    springs->apply(ps);
    return ps.f;
  }
  std::vector<double> product(const double* dx, const double* dv, Force::JacobianForm form) {
    std::vector<double> out(ps.x.size(), 0.0);
    springs->addJacobianProducts(ps, dx, dv, out.data(), form);
    return out;
  }
  // Central difference of f along dx (positions) or dv (velocities).
  std::vector<double> finiteDifference(const std::vector<double>& d, bool positions) {
    const double eps = 1e-6;
    std::vector<double>& s = positions ? ps.x : ps.v;
    const std::vector<double> s0 = s;
    for (std::size_t i = 0; i < s.size(); ++i) s[i] = s0[i] + eps * d[i];
    const std::vector<double> fp = force();
    for (std::size_t i = 0; i < s.size(); ++i) s[i] = s0[i] - eps * d[i];
    const std::vector<double> fm = force();
    s = s0;
    std::vector<double> out(s.size());
    for (std::size_t i = 0; i < s.size(); ++i) out[i] = (fp[i] - fm[i]) / (2 * eps);
    return out;
  }
};

std::vector<double> direction(int seed, std::size_t n) {
  std::vector<double> d(n);
  for (std::size_t i = 0; i < n; ++i) d[i] = std::sin(1.7 * static_cast<double>(i) + seed) + 0.3;
  return d;
}

double relativeError(const std::vector<double>& a, const std::vector<double>& b) {
  double num = 0.0, den = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    num += (a[i] - b[i]) * (a[i] - b[i]);
    den += b[i] * b[i];
  }
  return std::sqrt(num / den);
}

double dot(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) s += a[i] * b[i];
  return s;
}

}  // namespace

TEST(Jacobians, SpringProductsMatchFiniteDifferencesOfTheForce) {
  JacobianFixture fx;
  for (int seed = 0; seed < 3; ++seed) {
    const auto d = direction(seed, fx.ps.x.size());
    const auto dfdx = fx.product(d.data(), nullptr, Force::JacobianForm::Exact);
    const auto dfdv = fx.product(nullptr, d.data(), Force::JacobianForm::Exact);
    EXPECT_LT(relativeError(dfdx, fx.finiteDifference(d, true)), 1e-6) << seed;
    EXPECT_LT(relativeError(dfdv, fx.finiteDifference(d, false)), 1e-6) << seed;
    // Both at once is the sum.
    const auto both = fx.product(d.data(), d.data(), Force::JacobianForm::Exact);
    for (std::size_t i = 0; i < both.size(); ++i) EXPECT_NEAR(both[i], dfdx[i] + dfdv[i], 1e-12);
    // ∂f/∂v is exact in the symmetric form too.
    EXPECT_LT(relativeError(fx.product(nullptr, d.data(), Force::JacobianForm::Symmetric), dfdv),
              1e-14);
  }
}

TEST(Jacobians, SymmetricFormIsSymmetricNegativeSemidefiniteAndExactWhereItShouldBe) {
  JacobianFixture fx;
  const std::size_t n = fx.ps.x.size();
  for (int seed = 0; seed < 3; ++seed) {
    const auto a = direction(seed, n), b = direction(seed + 7, n);
    for (bool positions : {true, false}) {
      auto J = [&](const std::vector<double>& d) {
        return positions ? fx.product(d.data(), nullptr, Force::JacobianForm::Symmetric)
                         : fx.product(nullptr, d.data(), Force::JacobianForm::Symmetric);
      };
      const double ab = dot(a, J(b)), ba = dot(b, J(a));
      EXPECT_NEAR(ab, ba, 1e-12 * (std::abs(ab) + 1));
      EXPECT_LE(dot(a, J(a)), 1e-12);
    }
  }
  // A stretched spring at rest (l̇ = 0): the symmetric ∂f/∂x is the exact one.
  ParticleSystem ps;
  ps.add(particle(0, 0, 0));
  ps.add(particle(0.9, 0.5, -0.2));
  DampedSprings s({{0, 1, 40.0, 3.0, 0.5}});
  const auto d = direction(1, 6);
  std::vector<double> sym(6, 0.0), exact(6, 0.0);
  s.addJacobianProducts(ps, d.data(), nullptr, sym.data(), Force::JacobianForm::Symmetric);
  s.addJacobianProducts(ps, d.data(), nullptr, exact.data(), Force::JacobianForm::Exact);
  EXPECT_LT(relativeError(sym, exact), 1e-14);
}

TEST(Jacobians, DragAndGravity) {
  ParticleSystem ps;
  ps.add(particle(0, 1, 2));
  ps.add(particle(3, 4, 5, 2.0));
  const auto d = direction(0, 6);
  ViscousDrag drag(0.7);
  Gravity gravity({0, -9.81, 0});
  EXPECT_TRUE(drag.hasJacobians());
  EXPECT_TRUE(gravity.hasJacobians());
  std::vector<double> out(6, 0.0);
  drag.addJacobianProducts(ps, d.data(), d.data(), out.data(), Force::JacobianForm::Exact);
  for (std::size_t i = 0; i < 6; ++i) EXPECT_DOUBLE_EQ(out[i], -0.7 * d[i]);  // -k I dv
  std::fill(out.begin(), out.end(), 0.0);
  gravity.addJacobianProducts(ps, d.data(), d.data(), out.data(), Force::JacobianForm::Exact);
  for (double o : out) EXPECT_EQ(o, 0.0);
}

TEST(ImplicitEuler, ZeroLengthSpringGivesFiniteResults) {
  for (double len : {0.0, 1e-13, 1e-9}) {
    auto w = std::make_unique<World>();
    w->particles.add(particle(0, 0, 0));
    ParticleInit p = particle(len, 0, 0);
    p.v[1] = 0.5;
    w->particles.add(p);
    w->particles.addForce(
        std::make_unique<DampedSprings>(std::vector<SpringDef>{{0, 1, 100.0, 1.0, 1.0}}));
    w->integrator = makeIntegrator("implicit-euler");
    std::vector<double> out(6, 0.0);
    const auto d = direction(2, 6);
    for (auto form : {Force::JacobianForm::Symmetric, Force::JacobianForm::Exact}) {
      std::fill(out.begin(), out.end(), 0.0);
      w->particles.forces()[0]->addJacobianProducts(w->particles, d.data(), d.data(), out.data(),
                                                    form);
      for (double o : out) EXPECT_TRUE(std::isfinite(o)) << len;
    }
    // The symmetric form stays bounded by ks + kd however short the spring.
    std::fill(out.begin(), out.end(), 0.0);
    w->particles.forces()[0]->addJacobianProducts(w->particles, d.data(), d.data(), out.data(),
                                                  Force::JacobianForm::Symmetric);
    for (double o : out) EXPECT_LE(std::abs(o), 2 * (100.0 + 1.0) * 2 * 1.3) << len;
    for (int i = 0; i < 100; ++i) w->step(1e-2);
    EXPECT_NO_THROW(w->checkStable()) << len;
    EXPECT_EQ(implicitOf(*w).cgUnconverged(), 0) << len;
  }
}

TEST(ImplicitEuler, NeedsASystemWithForcesAndJacobians) {
  // A first-order system (like velocity fields): x' = -x. Not an ImplicitSystem.
  struct Decay final : OdeSystem {
    double x = 1.0, t = 0.0;
    std::size_t dim() const override { return 1; }
    void getState(double* out) const override { out[0] = x; }
    void setState(const double* in, double time) override { x = in[0], t = time; }
    void derivEval(double* out) override { out[0] = -x; }
    double time() const override { return t; }
  } sys;
  auto ie = makeIntegrator("implicit-euler");
  ASSERT_NE(ie, nullptr);
  try {
    ie->step(sys, 0.1);
    ADD_FAILURE() << "no error";
  } catch (const RunError& e) {
    EXPECT_NE(std::string(e.what()).find("implicit-euler"), std::string::npos) << e.what();
    EXPECT_EQ(e.exitCode(), kExitFailed);
  }
}

TEST(ImplicitEuler, IsRegisteredAndTheSceneKeysReachIt) {
  const auto& names = integratorNames();
  EXPECT_NE(std::find(names.begin(), names.end(), "implicit-euler"), names.end());
  const std::string scene = R"([scene]
name = "stiff"
[solver]
integrator = "implicit-euler"
dt = 0.01
cg_tolerance = 1e-7
cg_max_iterations = 17
cg_preconditioner = "block-jacobi"
cg_warm_start = false
[[particle]]
pinned = true
[[particle]]
position = [1.1, 0, 0]
[[spring]]
a = 0
b = 1
ks = 1e8
rest = 1.0
)";
  const SceneSpec s = parseSceneText(scene, "stiff.toml");
  EXPECT_EQ(s.cgTolerance, 1e-7);
  EXPECT_EQ(s.cgMaxIterations, 17);
  auto w = buildWorld(s);
  const ImplicitEuler& ie = implicitOf(*w);
  EXPECT_EQ(ie.cgTolerance(), 1e-7);
  EXPECT_EQ(ie.cgMaxIterations(), 17);
  EXPECT_EQ(ie.preconditioner(), ImplicitEuler::Preconditioner::BlockJacobi);
  EXPECT_FALSE(ie.warmStart());
  const SceneSpec d = parseSceneText("[scene]\nname = \"d\"\n", "d.toml");
  EXPECT_EQ(d.cgTolerance, IntegratorOptions{}.cgTolerance);
  EXPECT_EQ(d.cgMaxIterations, IntegratorOptions{}.cgMaxIterations);
  auto dw = buildWorld(parseSceneText(
      "[scene]\nname = \"d\"\n[solver]\nintegrator = \"implicit-euler\"\n", "d.toml"));
  EXPECT_EQ(implicitOf(*dw).preconditioner(), ImplicitEuler::Preconditioner::Hybrid);
  EXPECT_TRUE(implicitOf(*dw).warmStart());
  for (const char* bad :
       {"cg_tolerance = 0", "cg_tolerance = 2.0", "cg_max_iterations = 0",
        "cg_max_iterations = 1.5", "cg_tolerance = \"x\"", "cg_preconditioner = \"jacobi\"",
        "cg_preconditioner = 1", "cg_warm_start = 1"}) {
    try {
      parseSceneText(std::string("[scene]\nname = \"b\"\n[solver]\n") + bad + "\n", "b.toml");
      ADD_FAILURE() << "no error for " << bad;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("b.toml:4:"), std::string::npos) << e.what();
    }
  }
}

// A stiff dumbbell (ks = 1e5 N/m, rest 0.1 m) falling upright at 3 m/s onto the ground, one
// step of 1/30 s that would carry its lower end 5 cm through it. Inside the solve the lower
// end is constrained to land on the ground (B&W 1998 section 6): it ends exactly on it with
// no collision correction, and the upper end, solved around it, keeps the spring near its
// rest length. Putting the lower end back after the step (the collision pass alone, as for
// the explicit methods) would leave the spring 5 cm short: half its length.
TEST(ImplicitEuler, ParticlesCrossingAPlaneLandOnItInsideTheSolve) {
  auto w = std::make_unique<World>();
  for (double y : {0.05, 0.15}) {
    ParticleInit p = particle(0.0, y, 0.0, 0.1);
    p.v[1] = -3.0;
    w->particles.add(p);
  }
  w->particles.addForce(
      std::make_unique<DampedSprings>(std::vector<SpringDef>{{0, 1, 1e5, 1.0, 0.1}}));
  w->particles.addForce(std::make_unique<Gravity>(std::array<double, 3>{0, -9.81, 0}));
  w->colliders.push_back(std::make_unique<PlaneCollider>(
      std::array<double, 3>{0, 0, 0}, std::array<double, 3>{0, 1, 0}, ContactParams{0.0, 0.0}));
  w->integrator = makeIntegrator("implicit-euler");
  w->step(1.0 / 30);
  const auto& x = w->particles.x;
  EXPECT_EQ(x[1], 0.0) << "the lower end lands on the ground, exactly";
  EXPECT_EQ(x[0], 0.0);
  const double length = x[4] - x[1];
  EXPECT_NEAR(length, 0.1, 0.01) << "the spring is not compressed by the landing";
  EXPECT_EQ(w->particles.v[1], 0.0) << "restitution 0: the lower end stops";
  EXPECT_EQ(implicitOf(*w).crossingConstraints(), 1);
  EXPECT_EQ(implicitOf(*w).constrainedSolves(), 1);
  EXPECT_NE(implicitOf(*w).statistics().find("1 collider crossings solved as constraints"),
            std::string::npos)
      << implicitOf(*w).statistics();
}
