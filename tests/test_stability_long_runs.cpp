// test_stability_long_runs.cpp — 1e5 steps on the shared reference problems
// (sim/reference_problems.h). Invariants: the symplectic methods keep the energy of the
// harmonic oscillator and of the circular orbit bounded, with no secular drift, to the
// size their modified energy allows (symplectic Euler O(ωh), velocity Verlet O((ωh)²));
// dopri5's global error over 100 periods stays within a stated multiple of its tolerance.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "sim/reference_problems.h"
#include "sim/world.h"
#include "solvers/integrator.h"

using namespace partsim;

namespace {

struct EnergyRun {
  double worst = 0.0;       // max |E − E0| / |E0| over the run
  double firstTenth = 0.0;  // ... over the first 10 % of the steps
  double lastTenth = 0.0;   // ... over the last 10 %
};

EnergyRun runEnergy(void (*build)(World&), const char* method, double h, long long steps) {
  World w;
  build(w);
  w.integrator = makeIntegrator(method);
  const double e0 = w.energy();
  EnergyRun r;
  for (long long k = 1; k <= steps; ++k) {
    w.step(h);
    const double rel = std::abs(w.energy() - e0) / std::abs(e0);
    r.worst = std::max(r.worst, rel);
    if (k <= steps / 10) r.firstTenth = std::max(r.firstTenth, rel);
    if (k > steps - steps / 10) r.lastTenth = std::max(r.lastTenth, rel);
  }
  EXPECT_NO_THROW(w.checkStable()) << method;
  return r;
}

void buildOscillator(World& w) { reference::buildSpring(w, 0.0); }

}  // namespace

// Oscillator (ω = 2π, period 1 s), h = 1e-3: 1e5 steps = 100 periods, ωh = 6.3e-3.
// Symplectic Euler conserves H − (h/2) ω² m x v exactly, so |E − E0|/E0 ≤ ωh/2 (asserted ≤ ωh);
// velocity Verlet's energy error is (ωh)²/4 relative (asserted ≤ (ωh)²/2). No drift: the
// last tenth of the run is no worse than the first (within 10 % + rounding).
TEST(LongRuns, SymplecticMethodsKeepTheOscillatorEnergyBounded) {
  const double h = 1e-3, wh = reference::kSpringOmega * h;
  for (const char* method : {"symplectic-euler", "verlet"}) {
    const EnergyRun r = runEnergy(buildOscillator, method, h, 100000);
    const double bound = std::string(method) == "verlet" ? wh * wh / 2 : wh;
    std::printf("    %-16s oscillator: worst %.3g (bound %.3g), first tenth %.3g, last %.3g\n",
                method, r.worst, bound, r.firstTenth, r.lastTenth);
    EXPECT_LE(r.worst, bound) << method;
    EXPECT_LE(r.lastTenth, 1.1 * r.firstTenth + 1e-12) << method;
  }
}

// Circular orbit (period 1 s), h = 1e-3: 1e5 steps = 100 orbits. On a circular orbit the
// motion is uniform and the energy error of both methods is one order higher than on the
// oscillator (ω = 2π/T): asserted ≤ 2 (ωh)² for symplectic Euler, ≤ 2 (ωh)⁴ for Verlet; no
// secular drift, and the radius stays within 1 %.
TEST(LongRuns, SymplecticMethodsKeepTheOrbitEnergyBounded) {
  const double h = 1e-3, wh = 2 * M_PI / reference::kOrbitPeriod * h;
  for (const char* method : {"symplectic-euler", "verlet"}) {
    const EnergyRun r = runEnergy(reference::buildOrbit, method, h, 100000);
    const double bound = std::string(method) == "verlet" ? 2 * std::pow(wh, 4) : 2 * wh * wh;
    std::printf("    %-16s orbit: worst %.3g (bound %.3g), first tenth %.3g, last %.3g\n", method,
                r.worst, bound, r.firstTenth, r.lastTenth);
    EXPECT_LE(r.worst, bound) << method;
    EXPECT_LE(r.lastTenth, 1.1 * r.firstTenth + 1e-12) << method;
  }
  World w;
  reference::buildOrbit(w);
  w.integrator = makeIntegrator("verlet");
  double worstRadius = 0.0;
  for (int k = 1; k <= 100000; ++k) {
    w.step(h);
    worstRadius = std::max(worstRadius, reference::orbitRadiusError(w.particles));
  }
  EXPECT_LE(worstRadius, 0.01);
}

// dopri5 on the oscillator for 100 periods at tolerances 1e-6 and 1e-9: the global error
// grows about linearly with the periods (docs: ≈ 15·tol over 5 periods), so over 100 periods
// it stays below 500·tol; and it is not "accurate by luck": at 1e-6 it is above 1e-3·tol.
TEST(LongRuns, Dopri5KeepsItsGlobalErrorWithinAMultipleOfItsTolerance) {
  for (double tol : {1e-6, 1e-9}) {
    World w;
    reference::buildSpring(w, 0.0);
    IntegratorOptions o;
    o.dt = 1e-3;
    o.tolerance = tol;
    w.integrator = makeIntegrator("dopri5", o);
    double worst = 0.0;
    for (int k = 1; k <= 1000; ++k) {  // 100 s, error checked every 0.1 s
      w.advanceTo(k * 0.1);
      worst = std::max(worst, reference::springError(w.particles, 0.0));
    }
    std::printf("    dopri5 tol %g: worst error over 100 periods %.3g (= %.1f tol), %lld steps\n",
                tol, worst, worst / tol, w.steps());
    EXPECT_LE(worst, 500 * tol);
    EXPECT_GT(worst, 1e-3 * tol);
  }
}
