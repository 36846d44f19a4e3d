// test_integrators.cpp — every integrator against closed forms and invariants:
// the measured convergence order on a harmonic oscillator and on a projectile with linear
// drag, dopri5 meeting its tolerance (landing on frame times, colliding after each accepted
// step, stopping on step-size underflow), and energy over 1000 orbit periods (symplectic
// methods bounded, explicit Euler spiralling out). Prints the tables the docs quote.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "core/error.h"
#include "sim/forces/attraction.h"
#include "sim/forces/spring.h"
#include "sim/forces/unary.h"
#include "sim/reference_problems.h"
#include "sim/world.h"
#include "solvers/dopri5.h"

using namespace partsim;

namespace {

// The fixed-step integrators with their theoretical order; implicit-euler joins when this
// build has it.
std::vector<std::pair<std::string, double>> fixedStepMethods() {
  std::vector<std::pair<std::string, double>> m = {
      {"euler", 1}, {"symplectic-euler", 1}, {"midpoint", 2}, {"verlet", 2}, {"rk4", 4}};
  if (makeIntegrator("implicit-euler")) m.emplace_back("implicit-euler", 1);
  return m;
}

// A test problem with a closed-form solution: build() fills a World, error() is the
// largest deviation of the World's state from the solution at its current time.
struct Problem {
  std::string name;
  double duration;
  std::function<void(World&)> build;
  std::function<double(const World&)> error;
};

// The reference problems (closed forms) are shared with `partsim study`:
// sim/reference_problems.h. The oscillator is the undamped spring.
void buildOscillator(World& w) { reference::buildSpring(w, 0.0); }
double oscillatorError(const ParticleSystem& ps) { return reference::springError(ps, 0.0); }
using reference::buildDrag;
using reference::dragError;

const Problem kOscillator{"spring", 2.0, buildOscillator,
                          [](const World& w) { return oscillatorError(w.particles); }};
const Problem kDrag{"drag", 2.0, buildDrag, [](const World& w) { return dragError(w.particles); }};

// The maximum error over a fixed-step run with step h (checked after every step).
double maxErrorOverRun(const Problem& pb, const std::string& method, double h) {
  World w;
  pb.build(w);
  w.integrator = makeIntegrator(method);
  w.dt = h;
  const auto n = static_cast<long long>(std::llround(pb.duration / h));
  double e = 0.0;
  for (long long i = 1; i <= n; ++i) {
    w.advanceTo(static_cast<double>(i) * h);  // one step of h, landing on i·h exactly
    e = std::max(e, pb.error(w));
  }
  return e;
}

// A base step per order: small enough to be asymptotic, large enough that rk4's error
// at h/4 (~1e-9 here) is far above round-off (~1e-14 after a few thousand steps).
double baseStep(double order) { return order >= 4 ? 0.02 : 1e-3; }

std::map<std::string, std::map<std::string, std::pair<double, double>>> gOrders;

void checkOrders(const Problem& pb) {
  for (const auto& [name, order] : fixedStepMethods()) {
    const double h = baseStep(order);
    const double e1 = maxErrorOverRun(pb, name, h);
    const double e2 = maxErrorOverRun(pb, name, h / 2);
    const double e4 = maxErrorOverRun(pb, name, h / 4);
    const double p1 = std::log2(e1 / e2), p2 = std::log2(e2 / e4);
    gOrders[name][pb.name] = {p1, p2};
    std::printf("  %-8s %-17s h = %-6g e = %.3e, %.3e, %.3e  order %.3f, %.3f (theory %g)\n",
                pb.name.c_str(), name.c_str(), h, e1, e2, e4, p1, p2, order);
    const double tol = order >= 4 ? 0.3 : 0.15;
    EXPECT_NEAR(p1, order, tol) << name << " on " << pb.name;
    EXPECT_NEAR(p2, order, tol) << name << " on " << pb.name;
  }
}

}  // namespace

TEST(Convergence, MeasuredOrderOnTheHarmonicOscillatorMatchesTheory) { checkOrders(kOscillator); }

TEST(Convergence, MeasuredOrderOnTheDragProjectileMatchesTheory) {
  checkOrders(kDrag);
  std::printf("\n  measured order log2(e(h)/e(h/2)), log2(e(h/2)/e(h/4)):\n");
  std::printf("  %-17s %-17s %-17s\n", "integrator", "spring", "drag");
  for (const auto& [name, order] : fixedStepMethods()) {
    const auto& r = gOrders[name];
    if (!r.count("spring") || !r.count("drag")) continue;
    std::printf("  %-17s %6.3f, %6.3f    %6.3f, %6.3f    (theory %g)\n", name.c_str(),
                r.at("spring").first, r.at("spring").second, r.at("drag").first,
                r.at("drag").second, order);
  }
}

// ---- dopri5 -------------------------------------------------------------------------

namespace {

struct AdaptiveRun {
  double maxError = 0.0;
  long long evals = 0, accepted = 0, rejected = 0;
};

// Runs the oscillator for `duration` with dopri5, checking the error after every accepted
// step (advance() with the whole remaining time as hMax: the method picks every step).
AdaptiveRun dopri5Oscillator(double tolerance, double duration) {
  World w;
  buildOscillator(w);
  IntegratorOptions o;
  o.dt = 1e-3;
  o.tolerance = tolerance;
  w.integrator = makeIntegrator("dopri5", o);
  AdaptiveRun r;
  while (w.particles.t < duration) {
    const double h = w.integrator->advance(w.particles, duration - w.particles.t);
    EXPECT_GT(h, 0.0);
    r.maxError = std::max(r.maxError, oscillatorError(w.particles));
  }
  const auto& d = dynamic_cast<const Dopri5&>(*w.integrator);
  r.evals = d.derivEvals();
  r.accepted = d.acceptedSteps();
  r.rejected = d.rejectedSteps();
  return r;
}

}  // namespace

TEST(Dopri5, IsRegisteredAndAdaptive) {
  auto d = makeIntegrator("dopri5");
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(d->name(), "dopri5");
  EXPECT_TRUE(d->adaptive());
  for (const std::string& n : integratorNames())
    if (n != "dopri5") {
      EXPECT_FALSE(makeIntegrator(n)->adaptive()) << n;
    }
}

TEST(Dopri5, GlobalErrorFollowsTheToleranceAndCostsLessThanRk4) {
  // Per step the controller keeps the RMS of e_i / (tol (1 + |y_i|)) below 1. Only 2 of the
  // 12 state components move (the anchor is pinned, the motion is along x), so the RMS
  // lets each of them have sqrt(6) (1 + |y|) tol ≈ 4-10 tol of estimated local error. The
  // propagated solution is the 5th-order one, whose true local error is well below that
  // 4th-order estimate, but over the ~100 steps per period the errors add up: measured, the
  // global error over 5 periods is ≈ 15 tol at every tolerance (proportional to tol, as a
  // well-behaved controller should be). We require tol/1000 <= e <= 30 tol: the tolerance is
  // met up to that accumulation, and it is used (not ignored by ever-tiny steps).
  const double duration = 5.0;  // 5 periods
  std::vector<double> errors;
  std::printf("  tolerance  max error  error/tol  steps  rejected  evals  | rk4 evals (error)\n");
  for (double tol : {1e-4, 1e-6, 1e-8}) {
    const AdaptiveRun r = dopri5Oscillator(tol, duration);
    errors.push_back(r.maxError);
    // rk4 at equal accuracy: the fewest steps (on a 2^(k/4) grid) with error <= dopri5's.
    long long rk4Evals = -1;
    double rk4Error = 0.0;
    for (int k = 0; k < 80 && rk4Evals < 0; ++k) {
      const auto n = static_cast<long long>(std::ceil(10.0 * std::pow(2.0, k / 4.0)));
      const Problem pb{"spring", duration, buildOscillator, kOscillator.error};
      const double e = maxErrorOverRun(pb, "rk4", duration / static_cast<double>(n));
      if (e <= r.maxError) rk4Evals = 4 * n, rk4Error = e;
    }
    std::printf("  %-9g  %.3e  %9.3f  %5lld  %8lld  %5lld  | %lld (%.3e)\n", tol, r.maxError,
                r.maxError / tol, r.accepted, r.rejected, r.evals, rk4Evals, rk4Error);
    EXPECT_LE(r.maxError, 30 * tol) << "tolerance " << tol;
    EXPECT_GE(r.maxError, tol / 1000) << "tolerance " << tol;
    EXPECT_EQ(r.evals, 7 * r.accepted + 6 * r.rejected);  // fresh k1 per advance(), reused on retry
    // Loose: a 5th-order method beats 4th-order rk4 once the tolerance is tight.
    if (tol <= 1e-6 && rk4Evals > 0) {
      EXPECT_LT(r.evals, rk4Evals) << "tolerance " << tol;
    }
  }
  EXPECT_LT(errors[1], errors[0] / 10);
  EXPECT_LT(errors[2], errors[1] / 10);
}

TEST(Dopri5, AdvanceNeverExceedsHMaxAndKeepsItsProposal) {
  World w;
  buildOscillator(w);
  IntegratorOptions o;
  o.dt = 0.01;
  o.tolerance = 1e-6;
  w.integrator = makeIntegrator("dopri5", o);
  auto& d = dynamic_cast<Dopri5&>(*w.integrator);
  double h = d.advance(w.particles, 1.0);
  EXPECT_EQ(h, 0.01);  // the initial step is options.dt (accepted: it is small enough)
  EXPECT_EQ(w.particles.t, 0.01);
  const double proposal = d.proposedStep();
  EXPECT_GT(proposal, 0.01);
  const double t1 = w.particles.t;
  h = d.advance(w.particles, 1e-6);  // a frame time just ahead: the step is clipped
  EXPECT_EQ(h, 1e-6);
  EXPECT_EQ(w.particles.t, t1 + 1e-6);
  EXPECT_GE(d.proposedStep(), proposal);  // ... and the clipped step did not reset h
  h = d.advance(w.particles, 1.0);
  EXPECT_GT(h, 0.01);
  EXPECT_LE(h, proposal * 1.0000001);
}

TEST(Dopri5, WorldLandsExactlyOnFrameTimes) {
  // Frames at 24 fps with a tight tolerance: several accepted steps per frame, the last
  // one cut to the frame time. If the steps did not sum to the frame interval the state
  // would disagree with the closed form at the frame time by ~|v|·(missing time).
  World w;
  buildOscillator(w);
  IntegratorOptions o;
  o.dt = 1e-3;
  o.tolerance = 1e-9;
  w.integrator = makeIntegrator("dopri5", o);
  const int fps = 24, frames = 72;
  for (int k = 1; k <= frames; ++k) {
    const double target = k / static_cast<double>(fps);
    const double smallest = w.advanceTo(target);
    ASSERT_EQ(w.particles.t, target) << "frame " << k;
    ASSERT_GT(smallest, 0.0);
    ASSERT_LE(smallest, 1.0 / fps + 1e-15);
    ASSERT_LT(oscillatorError(w.particles), 1e-6) << "frame " << k;
  }
  EXPECT_GT(w.steps(), 2 * frames);  // it really took several steps per frame
  EXPECT_EQ(w.steps(), dynamic_cast<const Dopri5&>(*w.integrator).acceptedSteps());
}

TEST(Dopri5, BouncingBallCollidesAfterEachAcceptedStepAndNeverEndsBelowThePlane) {
  // Free fall has zero local error, so dopri5 grows its step to the whole frame: the
  // collider then sees each (large) accepted step and must put the ball back on the plane.
  const double kr = 0.7, h0 = 2.0;
  World w;
  ParticleInit p;
  p.x[1] = h0;
  w.particles.add(p);
  w.particles.addForce(std::make_unique<Gravity>(std::array<double, 3>{0, -9.81, 0}));
  w.colliders.push_back(std::make_unique<PlaneCollider>(
      std::array<double, 3>{0, 0, 0}, std::array<double, 3>{0, 1, 0}, ContactParams{kr, 0.0}));
  IntegratorOptions o;
  o.dt = 1e-3;
  o.tolerance = 1e-6;
  w.integrator = makeIntegrator("dopri5", o);
  w.restSpeed = 0.05;
  const int fps = 240;
  double prevVy = 0.0, firstApex = -1.0;
  int bounces = 0;
  for (int k = 1; k <= 4 * fps; ++k) {
    w.advanceTo(k / static_cast<double>(fps));
    ASSERT_GE(w.particles.x[1], 0.0) << "frame " << k;
    const double vy = w.particles.v[1];
    if (prevVy < 0 && vy > 0) ++bounces;
    if (prevVy > 0 && vy <= 0 && firstApex < 0) firstApex = w.particles.x[1];
    prevVy = vy;
  }
  EXPECT_GE(bounces, 3);
  EXPECT_GT(w.colliders[0]->contacts, 2);
  EXPECT_NEAR(firstApex, kr * kr * h0, 0.1 * kr * kr * h0);  // restitution applied once
}

namespace {
// An ODE whose derivative flips sign by 1e20 at every evaluation: no step is smooth
// enough, so the controller must shrink h below round-off and give up.
class Chattering final : public OdeSystem {
 public:
  std::size_t dim() const override { return 1; }
  void getState(double* out) const override { out[0] = y_; }
  void setState(const double* in, double t) override { y_ = in[0], t_ = t; }
  void derivEval(double* out) override { out[0] = (++n_ % 2) ? 1e20 : -1e20; }
  double time() const override { return t_; }

 private:
  double y_ = 0.0, t_ = 3.5;
  long long n_ = 0;
};
}  // namespace

TEST(Dopri5, StepSizeUnderflowStopsWithAClearMessage) {
  Chattering sys;
  auto d = makeIntegrator("dopri5");
  try {
    d->advance(sys, 1.0);
    FAIL() << "expected RunError";
  } catch (const RunError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("underflow"), std::string::npos) << m;
    EXPECT_NE(m.find("t = 3.5"), std::string::npos) << m;
    EXPECT_EQ(sys.time(), 3.5);  // left at the start of the failed step
  }
}

// ---- energy over 1000 orbit periods -------------------------------------------------

namespace {

// The orbit of sim/reference_problems.h: period 1 s, step T/100, 1000 periods.
constexpr double kOrbitPeriod = reference::kOrbitPeriod, kOrbitStep = kOrbitPeriod / 100;
constexpr int kOrbitPeriods = 1000;
using reference::buildOrbit;

struct OrbitRun {
  double finalDrift = 0.0, maxDrift = 0.0;  // |E - E0| / |E0|
  double finalRadius = 0.0;
  double finalEnergyChange = 0.0;  // E - E0, signed: > 0 means the orbit gained energy
  long long evals = 0;
  std::string failure;  // what it threw, if it did
};

OrbitRun runOrbit(const std::string& method) {
  World w;
  buildOrbit(w);
  IntegratorOptions o;
  o.dt = kOrbitStep;
  o.tolerance = 1e-6;
  w.integrator = makeIntegrator(method, o);
  w.dt = kOrbitStep;
  OrbitRun r;
  const double e0 = w.energy();
  // Fixed-step methods: energy after every step. dopri5 chooses its own steps between
  // samples every 1/10 period (a sample every step would cap it at the fixed step).
  const int perPeriod = method == "dopri5" ? 10 : 100;
  try {
    for (int k = 1; k <= kOrbitPeriods * perPeriod; ++k) {
      w.advanceTo(k * kOrbitPeriod / perPeriod);
      const double drift = std::abs(w.energy() - e0) / std::abs(e0);
      r.maxDrift = std::max(r.maxDrift, drift);
      r.finalDrift = drift;
      r.finalEnergyChange = w.energy() - e0;
    }
  } catch (const Error& e) {
    r.failure = e.what();
  }
  r.finalRadius = std::hypot(w.particles.x[3], w.particles.x[4], w.particles.x[5]);
  r.evals = w.integrator->derivEvals();
  return r;
}

}  // namespace

TEST(Energy, SymplecticMethodsStayBoundedOver1000OrbitsWhileEulerSpiralsOut) {
  std::vector<std::string> methods = {"euler",  "midpoint",         "rk4",
                                      "verlet", "symplectic-euler", "dopri5"};
  if (makeIntegrator("implicit-euler")) methods.push_back("implicit-euler");
  std::map<std::string, OrbitRun> runs;
  std::printf("  %d periods, h = T/100 (dopri5: tolerance 1e-6, its own steps)\n", kOrbitPeriods);
  std::printf("  %-17s %-12s %-12s %-12s %s\n", "integrator", "final drift", "max drift",
              "final radius", "deriv evals");
  for (const auto& m : methods) {
    const OrbitRun r = runOrbit(m);
    runs[m] = r;
    std::printf("  %-17s %-12.3e %-12.3e %-12.4g %lld %s\n", m.c_str(), r.finalDrift, r.maxDrift,
                r.finalRadius, r.evals, r.failure.c_str());
  }
  for (const char* m : {"symplectic-euler", "verlet"}) {
    EXPECT_TRUE(runs[m].failure.empty()) << m << ": " << runs[m].failure;
    EXPECT_LT(runs[m].maxDrift, 1e-2) << m;  // bounded at every step, not just at the end
  }
  const OrbitRun& euler = runs["euler"];
  EXPECT_GT(euler.finalDrift,
            10 * std::max(runs["symplectic-euler"].maxDrift, runs["verlet"].maxDrift));
  EXPECT_GT(euler.finalEnergyChange, 0.0);  // explicit Euler gains energy: it spirals out
  EXPECT_GT(euler.finalRadius, 2.0);
  EXPECT_TRUE(runs["dopri5"].failure.empty()) << runs["dopri5"].failure;
}
