// test_fields.cpp — force fields (vortex, sink/source, wind, point-attraction) against
// their formulas, and velocity fields (the lecture's "particle in a flow field", ẋ = g(x, t))
// against closed-form integral curves: circles of the rotation field, the invariant walls and
// area preservation of the double gyre; scene validation of both.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/error.h"
#include "scene/scene_spec.h"
#include "scene/world_builder.h"
#include "sim/flow_system.h"
#include "sim/forces/fields.h"
#include "sim/random.h"
#include "sim/world.h"
#include "test_helpers.h"

using namespace partsim;
using testutil::errorOf;
using testutil::kHead;
using testutil::worldOf;

namespace {

constexpr double kPi = 3.14159265358979323846;

std::string num(double v) {  // round-trips, unlike std::to_string's 6 decimals
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// One particle at (1, 0, 0) in a rotation about the z axis with angular velocity ω.
std::string rotationScene(const std::string& integrator, double omega, double dt,
                          const std::string& solverExtra = "") {
  return "[scene]\nname = \"rot\"\nfps = 10\n[solver]\nintegrator = \"" + integrator + "\"\n" +
         solverExtra + "dt = " + num(dt) +
         "\n[[particle]]\nposition = [1.0, 0.0, 0.0]\n"
         "[[field]]\ntype = \"rotation\"\naxis = [0.0, 0.0, 1.0]\nomega = " +
         num(omega) + "\n";
}

double radius(const World& w) { return std::hypot(w.particles.x[0], w.particles.x[1]); }

// |x(T) − x_exact(T)| after advancing the rotation scene to T.
double rotationError(const std::string& integrator, double omega, double dt, double T) {
  auto w = worldOf(rotationScene(integrator, omega, dt));
  w->dt = dt;
  w->advanceTo(T);
  return std::hypot(w->particles.x[0] - std::cos(omega * T),
                    w->particles.x[1] - std::sin(omega * T));
}

// Forces on one particle at rest at x (mass m), from the forces of a built world.
std::array<double, 3> forceAt(World& w, const std::array<double, 3>& x, double t = 0.0,
                              const std::array<double, 3>& v = {0, 0, 0}, double m = 1.0) {
  ParticleSystem& ps = w.particles;
  if (ps.count() == 0) {
    ParticleInit p;
    p.mass = m;
    ps.add(p);
  }
  std::copy(x.begin(), x.end(), ps.x.begin());
  std::copy(v.begin(), v.end(), ps.v.begin());
  ps.t = t;
  ps.computeForces();
  return {ps.f[0], ps.f[1], ps.f[2]};
}

}  // namespace

// ---- velocity fields ---------------------------------------------------------------------

TEST(RotationField, Rk4FollowsTheCircleAndEulerSpiralsOut) {
  // ẋ = ω ẑ × x: the integral curve through (1, 0, 0) is the unit circle, angle ω t.
  const double omega = 2.0, T = 2 * kPi / omega, dt = 0.01;
  auto w = worldOf(rotationScene("rk4", omega, dt));
  ASSERT_TRUE(w->flow);
  ASSERT_EQ(w->flow->dim(), 3u);  // first order: positions only
  w->dt = dt;
  for (int k = 1; k <= 10; ++k) {
    const double t = T * k / 10.0;
    w->advanceTo(t);
    EXPECT_NEAR(radius(*w), 1.0, 1e-8) << t;
    EXPECT_NEAR(w->particles.x[0], std::cos(omega * t), 1e-7) << t;
    EXPECT_NEAR(w->particles.x[1], std::sin(omega * t), 1e-7) << t;
    EXPECT_EQ(w->particles.x[2], 0.0);
    // The velocity shown is the flow's: v = ω ẑ × x.
    EXPECT_NEAR(w->particles.v[0], -omega * w->particles.x[1], 1e-12);
    EXPECT_NEAR(w->particles.v[1], omega * w->particles.x[0], 1e-12);
  }
  EXPECT_NEAR(std::atan2(w->particles.x[1], w->particles.x[0]), 0.0, 1e-7);  // one revolution

  // Euler: each step multiplies the radius by |1 + iωh| = sqrt(1 + (ωh)²) exactly.
  auto e = worldOf(rotationScene("euler", omega, dt));
  e->dt = dt;
  const double h = e->advanceTo(T);
  const double steps = std::round(T / h);
  EXPECT_GT(radius(*e), 1.01);
  EXPECT_NEAR(radius(*e), std::pow(1.0 + omega * omega * h * h, steps / 2.0), 1e-10);
}

TEST(RotationField, Dopri5TracesTheCircleThroughTheSameInterface) {
  const double omega = 3.0, T = 2 * kPi / omega;
  auto w = worldOf(rotationScene("dopri5", omega, 0.1, "tolerance = 1e-10\n"));
  ASSERT_TRUE(w->integrator->adaptive());
  w->advanceTo(T);
  EXPECT_NEAR(radius(*w), 1.0, 1e-7);
  EXPECT_NEAR(w->particles.x[0], 1.0, 1e-6);
  EXPECT_NEAR(w->particles.x[1], 0.0, 1e-6);
  EXPECT_DOUBLE_EQ(w->particles.t, T);
}

TEST(RotationField, ErrorRatioWhenHalvingDtShowsTheOrder) {
  const double omega = 1.0, T = 2 * kPi;
  const double rk4 = rotationError("rk4", omega, 0.1, T) / rotationError("rk4", omega, 0.05, T);
  const double eul =
      rotationError("euler", omega, 0.002, T) / rotationError("euler", omega, 0.001, T);
  const double mid =
      rotationError("midpoint", omega, 0.02, T) / rotationError("midpoint", omega, 0.01, T);
  EXPECT_NEAR(rk4, 16.0, 2.0);
  EXPECT_NEAR(mid, 4.0, 0.5);
  EXPECT_NEAR(eul, 2.0, 0.2);
}

namespace {
// A double gyre in the xy plane (domain [0, 2] × [0, 1] m) with the classic parameters.
std::string gyreScene(double dt, const std::string& particles) {
  return "[scene]\nname = \"gyre\"\nfps = 10\n[solver]\nintegrator = \"rk4\"\ndt = " + num(dt) +
         "\n" + particles +
         "[[field]]\ntype = \"double-gyre\"\namplitude = 0.1\nepsilon = 0.25\n"
         "omega = 0.6283185307179586\n";
}
std::string particleAt(double x, double y) {
  return "[[particle]]\nposition = [" + num(x) + ", " + num(y) + ", 0.0]\n";
}
double triangleArea(const std::vector<double>& x) {
  const double ax = x[3] - x[0], ay = x[4] - x[1], bx = x[6] - x[0], by = x[7] - x[1];
  return 0.5 * (ax * by - ay * bx);
}
}  // namespace

TEST(DoubleGyre, MatchesTheStreamFunctionAtStageTimes) {
  // g = (−∂ψ/∂y, ∂ψ/∂x) of ψ = A sin(π f(x, t)) sin(π y): compare with finite differences of
  // ψ at a time with sin(ωt) ≠ 0, through the solver interface (setState's t).
  auto w = worldOf(gyreScene(0.01, particleAt(0.3, 0.4)));
  const double A = 0.1, eps = 0.25, om = 0.6283185307179586, t = 2.1, x = 0.7, y = 0.35;
  auto psi = [&](double px, double py) {
    const double s = eps * std::sin(om * t);
    return A * std::sin(kPi * (s * px * px + (1 - 2 * s) * px)) * std::sin(kPi * py);
  };
  double state[3] = {x, y, 0.0}, g[3];
  w->flow->setState(state, t);
  w->flow->derivEval(g);
  const double d = 1e-6;
  EXPECT_NEAR(g[0], -(psi(x, y + d) - psi(x, y - d)) / (2 * d), 1e-8);
  EXPECT_NEAR(g[1], (psi(x + d, y) - psi(x - d, y)) / (2 * d), 1e-8);
  EXPECT_EQ(g[2], 0.0);
  double g0[3];
  w->flow->setState(state, 0.0);
  w->flow->derivEval(g0);
  EXPECT_GT(std::abs(g[0] - g0[0]), 1e-3);  // time-dependent
}

TEST(DoubleGyre, WallsAreInvariantAndTheFlowPreservesArea) {
  // Particles on the bottom wall (y = 0) and the left wall (x = 0) stay on them exactly;
  // a small triangle keeps its area (the flow is divergence-free; the triangle is small
  // enough, 1 µm, that its edges stay straight: the area error then shrinks with its size).
  const double s = 1e-6;
  const std::string parts = particleAt(0.6, 0.3) + particleAt(0.6 + s, 0.3) +
                            particleAt(0.6, 0.3 + s) + particleAt(1.3, 0.0) + particleAt(0.0, 0.45);
  auto w = worldOf(gyreScene(0.01, parts));
  w->dt = 0.01;
  const double a0 = triangleArea(w->particles.x);
  const double bottomX0 = w->particles.x[9], leftY0 = w->particles.x[13];
  w->advanceTo(10.0);  // one period of the perturbation
  const auto& x = w->particles.x;
  EXPECT_NEAR(triangleArea(x) / a0, 1.0, 1e-3);
  EXPECT_EQ(x[10], 0.0);                       // still on the bottom wall
  EXPECT_GT(std::abs(x[9] - bottomX0), 0.05);  // ... but moved along it
  EXPECT_EQ(x[12], 0.0);                       // still on the left wall
  EXPECT_GT(std::abs(x[13] - leftY0), 0.01);
  for (std::size_t i = 0; i < 5; ++i) {  // inside the domain
    EXPECT_GE(x[3 * i], 0.0);
    EXPECT_LE(x[3 * i], 2.0);
    EXPECT_GE(x[3 * i + 1], 0.0);
    EXPECT_LE(x[3 * i + 1], 1.0);
  }
}

TEST(DoubleGyre, Rk4ConvergesAtFourthOrderOnTheTimeDependentFlow) {
  // Only if every stage sees its own time (setState's t) is rk4 fourth order here.
  auto at = [&](double dt) {
    auto w = worldOf(gyreScene(dt, particleAt(0.9, 0.2)));
    w->dt = dt;
    w->advanceTo(5.0);
    return std::array<double, 2>{w->particles.x[0], w->particles.x[1]};
  };
  const auto ref = at(0.1 / 64);
  auto err = [&](double dt) {
    const auto p = at(dt);
    return std::hypot(p[0] - ref[0], p[1] - ref[1]);
  };
  EXPECT_NEAR(err(0.1) / err(0.05), 16.0, 3.0);
}

TEST(VelocityFields, AddUpAreTimedAndGiveEmittedParticlesTheFlowVelocity) {
  auto w = worldOf(
      "[scene]\nname = \"flow\"\nfps = 10\n[solver]\ndt = 0.01\n"
      "[[field]]\ntype = \"uniform\"\nvelocity = [0.5, 0.0, 0.0]\n"
      "[[field]]\ntype = \"rotation\"\naxis = [0.0, 1.0, 0.0]\nomega = 1.0\n"
      "[[emitter]]\nposition = [1.0, 0.0, 0.0]\nrate = 50\nspeed = 0.0\n");
  EXPECT_EQ(w->integrator->name(), "rk4");  // the default integrator of a flow scene
  w->advanceTo(0.5);
  ASSERT_GT(w->particles.count(), 10u);
  for (std::size_t i = 0; i < w->particles.count(); ++i) {
    const double* x = &w->particles.x[3 * i];
    const double* v = &w->particles.v[3 * i];
    // g = u + ω ŷ × x = (0.5 + z, 0, −x)
    EXPECT_NEAR(v[0], 0.5 + x[2], 1e-12);
    EXPECT_NEAR(v[1], 0.0, 1e-12);
    EXPECT_NEAR(v[2], -x[0], 1e-12);
  }
  int fields = 0;
  for (const auto& e : w->effectTimings())
    if (e.kind == "field") {
      ++fields;
      EXPECT_GT(e.count, 0);
    }
  EXPECT_EQ(fields, 2);
}

// ---- force fields ------------------------------------------------------------------------

TEST(PointAttraction, CircularOrbitKeepsItsRadiusAndThePotentialMatchesTheForce) {
  // f = −k m x/|x|³: a circular orbit of radius R has speed sqrt(k/R).
  const double k = 2.0, R = 1.5, m = 0.3;
  auto w = worldOf(kHead + "[solver]\nintegrator = \"rk4\"\ndt = 0.001\n" +
                   "[[particle]]\nposition = [1.5, 0.0, 0.0]\nvelocity = [0.0, 0.0, " +
                   num(std::sqrt(k / R)) + "]\nmass = 0.3\n" +
                   "[[force]]\ntype = \"point-attraction\"\ncenter = [0.0, 0.0, 0.0]\nk = 2.0\n");
  const double period = 2 * kPi * std::sqrt(R * R * R / k);
  w->dt = 1e-3;
  const double e0 = w->energy();
  for (int i = 1; i <= 8; ++i) {
    w->advanceTo(period * i / 8.0);
    EXPECT_NEAR(std::hypot(w->particles.x[0], w->particles.x[2]), R, 1e-8);
  }
  EXPECT_NEAR(w->particles.x[0], R, 1e-6);  // back where it started
  EXPECT_NEAR(w->energy(), e0, 1e-9);

  // −∇U = f, with softening, by central differences.
  PointAttraction pa("point-attraction", {0.2, -0.1, 0.3}, k, 0.4);
  ParticleSystem ps;
  ParticleInit p;
  p.mass = m;
  p.x[0] = 0.7, p.x[1] = 0.5, p.x[2] = -0.2;
  ps.add(p);
  pa.apply(ps);
  const double d = 1e-6;
  for (int c = 0; c < 3; ++c) {
    ps.x[c] = p.x[c] + d;
    const double up = pa.potentialEnergy(ps);
    ps.x[c] = p.x[c] - d;
    const double down = pa.potentialEnergy(ps);
    ps.x[c] = p.x[c];
    EXPECT_NEAR(ps.f[c], -(up - down) / (2 * d), 1e-8) << c;
  }
}

TEST(Sink, AParticleAtRestAcceleratesTowardThePoint) {
  // |a| = S d / (d² + s²)^{3/2} toward the centre; a source pushes away with the same.
  const double S = 3.0, s = 0.5, d = 2.0, m = 0.25;
  for (const std::string type : {"sink", "source"}) {
    auto w = worldOf(kHead + "[solver]\nintegrator = \"rk4\"\ndt = 0.0001\n" +
                     "[[particle]]\nposition = [1.0, 3.0, 0.0]\nmass = 0.25\n[[force]]\ntype = \"" +
                     type + "\"\ncenter = [1.0, 1.0, 0.0]\nstrength = 3.0\nsoftening = 0.5\n");
    const double a = S * d / std::pow(d * d + s * s, 1.5) * (type == "sink" ? 1.0 : -1.0);
    std::vector<double> deriv(6);
    w->particles.derivEval(deriv.data());
    EXPECT_NEAR(deriv[3], 0.0, 1e-15);
    EXPECT_NEAR(deriv[4], -a, 1e-14) << type;  // dv/dt = f/m, toward (1, 1, 0) for a sink
    EXPECT_NEAR(w->particles.f[1], -m * a, 1e-14);
    w->dt = 1e-4;
    const double T = 0.01;
    w->advanceTo(T);
    EXPECT_NEAR(w->particles.x[1] - 3.0, -0.5 * a * T * T, 1e-3 * std::abs(a) * T * T) << type;
    EXPECT_EQ(w->particles.x[0], 1.0);
  }
}

TEST(Vortex, ForceIsTangentialWithTheFormulasMagnitude) {
  // f = m S (â × r)/(|r|² + c²) − m P r / sqrt(|r|² + c²), r ⟂ the axis.
  const double S = 2.0, c = 0.3, m = 0.5;
  auto w = worldOf(kHead +
                   "[[force]]\ntype = \"vortex\"\ncenter = [1.0, 0.0, 0.0]\n"
                   "axis = [0.0, 2.0, 0.0]\nstrength = 2.0\ncore = 0.3\n");
  const std::array<double, 3> pts[] = {{1.8, 5.0, 0.0}, {0.5, -2.0, 0.4}, {1.0, 1.0, 0.05}};
  for (const auto& x : pts) {
    const auto f = forceAt(*w, x, 0.0, {0, 0, 0}, m);
    const double r[3] = {x[0] - 1.0, 0.0, x[2]};  // ⟂ the y axis through (1, 0, 0)
    const double rho = std::hypot(r[0], r[2]);
    EXPECT_NEAR(f[0] * r[0] + f[2] * r[2], 0.0, 1e-14);  // ⟂ radial
    EXPECT_EQ(f[1], 0.0);                                // ⟂ axis
    EXPECT_NEAR(std::hypot(f[0], f[2]), m * S * rho / (rho * rho + c * c), 1e-14);
    EXPECT_NEAR(f[0], m * S * r[2] / (rho * rho + c * c), 1e-14);  // â × r = (r_z, 0, −r_x)
  }
  // On the axis the core keeps it finite (zero); the pull points inward.
  auto p = worldOf(kHead +
                   "[[force]]\ntype = \"vortex\"\naxis = [0.0, 0.0, 1.0]\nstrength = 1.0\n"
                   "core = 0.1\npull = 4.0\n");
  const auto f0 = forceAt(*p, {0, 0, 7});
  EXPECT_EQ(std::hypot(f0[0], f0[1]), 0.0);
  const auto f1 = forceAt(*p, {0.2, 0, 0});
  const double d2 = 0.04 + 0.01;
  EXPECT_NEAR(f1[0], -4.0 * 0.2 / std::sqrt(d2), 1e-14);
  EXPECT_NEAR(f1[1], 1.0 * 0.2 / d2, 1e-14);  // ẑ × x̂ = ŷ
}

namespace {
std::string windScene(int seed, double turbulence) {
  return "[scene]\nname = \"wind\"\nseed = " + std::to_string(seed) +
         "\n[[force]]\ntype = \"wind\"\nvelocity = [3.0, 0.0, -1.0]\nk = 0.2\nturbulence = " +
         num(turbulence) + "\nscale = 0.5\n";
}
}  // namespace

TEST(Wind, TurbulenceIsDeterministicSeededAndSmooth) {
  const std::array<double, 3> x{0.3, 1.2, -0.7}, v{1.0, 0.5, 0.0};
  auto a = worldOf(windScene(7, 1.5));
  auto b = worldOf(windScene(7, 1.5));
  auto c = worldOf(windScene(8, 1.5));
  const auto fa = forceAt(*a, x, 0.4, v), fb = forceAt(*b, x, 0.4, v), fc = forceAt(*c, x, 0.4, v);
  EXPECT_EQ(fa, fb);  // bit-identical for the same seed
  EXPECT_GT(std::hypot(fa[0] - fc[0], fa[1] - fc[1], fa[2] - fc[2]), 1e-3);

  // No turbulence: exactly f = k (w − v).
  auto calm = worldOf(windScene(7, 0.0));
  const auto f0 = forceAt(*calm, x, 0.4, v);
  EXPECT_EQ(f0[0], 0.2 * (3.0 - 1.0));
  EXPECT_EQ(f0[1], 0.2 * (0.0 - 0.5));
  EXPECT_EQ(f0[2], 0.2 * (-1.0 - 0.0));

  // Smooth and time-varying: a small dt changes the force a little, a large one a lot.
  const auto fs = forceAt(*a, x, 0.4 + 1e-6, v);
  const double small = std::hypot(fs[0] - fa[0], fs[1] - fa[1], fs[2] - fa[2]);
  const auto fl = forceAt(*a, x, 1.4, v);
  const double large = std::hypot(fl[0] - fa[0], fl[1] - fa[1], fl[2] - fa[2]);
  EXPECT_LT(small, 1e-4);
  EXPECT_GT(small, 0.0);
  EXPECT_GT(large, 1e-2);

  // The gusts have RMS speed `turbulence` (averaged over space).
  Wind wind({3.0, 0.0, -1.0}, 0.2, 1.5, 0.5, 7, 3000);
  Pcg32 rng(99);
  double sum = 0.0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double p[3] = {rng.uniform(-20, 20), rng.uniform(-20, 20), rng.uniform(-20, 20)};
    const auto w = wind.airVelocity(p, 0.0);
    sum += (w[0] - 3.0) * (w[0] - 3.0) + w[1] * w[1] + (w[2] + 1.0) * (w[2] + 1.0);
  }
  EXPECT_NEAR(std::sqrt(sum / n), 1.5, 0.15);
}

// ---- scene validation -------------------------------------------------------------------

TEST(FieldScenes, ValidationErrorsNameFileLineColumn) {
  const std::string field = "[[field]]\ntype = \"rotation\"\n";
  EXPECT_CONTAINS(errorOf(kHead + field + "[[force]]\ntype = \"gravity\"\n"),
                  "bad.toml:5:1: [[force]]: a scene with velocity fields (the first [[field]] is "
                  "at line 3) cannot have forces or springs");
  EXPECT_CONTAINS(errorOf(kHead + "[[particle]]\n[[particle]]\nposition = [1.0, 0.0, 0.0]\n" +
                          "[[spring]]\na = 0\nb = 1\n" + field),
                  "bad.toml:6:1: [[spring]]: a scene with velocity fields");
  EXPECT_CONTAINS(errorOf(kHead + "[solver]\nintegrator = \"symplectic-euler\"\n" + field),
                  "bad.toml:4:14: [solver] integrator: \"symplectic-euler\" needs the x/v split");
  EXPECT_CONTAINS(errorOf(kHead + "[solver]\nintegrator = \"verlet\"\n" + field),
                  "use one of euler | midpoint | rk4 | dopri5");
  EXPECT_CONTAINS(errorOf(kHead + "[solver]\nintegrator = \"implicit-euler\"\n" + field),
                  "[solver] integrator: \"implicit-euler\" needs the x/v split");
  EXPECT_CONTAINS(errorOf(kHead + field + "omegaa = 2.0\n"),
                  "bad.toml:5:1: [[field]] omegaa: unknown key; did you mean 'omega'?");
  EXPECT_CONTAINS(errorOf(kHead + "[[field]]\ntype = \"double-gyr\"\n"),
                  "bad.toml:4:8: [[field]] type: expected one of rotation | double-gyre | uniform, "
                  "got \"double-gyr\" (did you mean \"double-gyre\"?)");
  EXPECT_CONTAINS(errorOf(kHead + "[[field]]\nomega = 1.0\n"),
                  "bad.toml:3:1: [[field]]: missing required key 'type'");
  EXPECT_CONTAINS(errorOf(kHead + field + "axis = [0.0, 0.0, 0.0]\n"),
                  "bad.toml:5:8: [[field]] axis: expected a non-zero direction");
  EXPECT_CONTAINS(
      errorOf(kHead + "[[field]]\ntype = \"double-gyre\"\ny_axis = [1.0, 1.0, 0.0]\n"),
      "bad.toml:5:10: [[field]] y_axis: expected x_axis and y_axis to be perpendicular");
  EXPECT_CONTAINS(errorOf(kHead + "[[field]]\ntype = \"double-gyre\"\nsize = 0\n"),
                  "[[field]] size: expected a length in metres, > 0, got 0");
  // Overrides: --integrator verlet on a flow scene.
  SceneSpec s = parseSceneText(kHead + field, "ok.toml");
  EXPECT_EQ(s.integrator, "rk4");
  s.integrator = "verlet";
  try {
    validateOverrides(s);
    ADD_FAILURE() << "no error for --integrator verlet on a flow scene";
  } catch (const InputError& e) {
    EXPECT_CONTAINS(std::string(e.what()), "--integrator: \"verlet\" needs the x/v split");
  }
}

TEST(FieldScenes, ForceFieldKeysAreValidated) {
  EXPECT_CONTAINS(errorOf(kHead + "[[force]]\ntype = \"vortex\"\naxis = [0.0, 0.0, 0.0]\n"),
                  "bad.toml:5:8: [[force]] axis: expected a non-zero direction");
  EXPECT_CONTAINS(errorOf(kHead + "[[force]]\ntype = \"vortex\"\ncore = -1.0\n"),
                  "bad.toml:5:8: [[force]] core: expected a core radius in metres, > 0, got -1");
  EXPECT_CONTAINS(errorOf(kHead + "[[force]]\ntype = \"wind\"\nturbulense = 1.0\n"),
                  "bad.toml:5:1: [[force]] turbulense: unknown key; did you mean 'turbulence'?");
  EXPECT_CONTAINS(errorOf(kHead + "[[force]]\ntype = \"wind\"\nscale = 0.0\n"),
                  "[[force]] scale: expected a gust length in metres, > 0");
  EXPECT_CONTAINS(errorOf(kHead + "[[force]]\ntype = \"sink\"\nstrength = -1.0\n"),
                  "[[force]] strength: expected a strength in m³/s², >= 0, got -1");
  EXPECT_CONTAINS(errorOf(kHead + "[[force]]\ntype = \"point-atraction\"\n"),
                  "did you mean \"point-attraction\"?");
  // A key of another type is unknown here.
  EXPECT_CONTAINS(errorOf(kHead + "[[force]]\ntype = \"sink\"\nturbulence = 1.0\n"),
                  "[[force]] turbulence: unknown key");
}

TEST(FieldScenes, CheckListsTheFields) {
  const auto dir = testutil::freshDir("fields_check");
  const std::string path = testutil::writeFile(
      dir / "gyre.toml",
      kHead + "[[field]]\ntype = \"double-gyre\"\n[[field]]\ntype = \"uniform\"\n");
  const auto r = testutil::run("check " + path);
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_CONTAINS(r.out, "fields     double-gyre uniform");
  EXPECT_CONTAINS(r.out, "solver     rk4");
}
