// The Arenstorf orbit and the Kepler problem with e = 0.9 (sim/reference_problems.h), the
// closed forms `partsim study` measures against: each returns to its start after one period
// (rk4 at a small step, converging at fourth order), and the Kepler energy is -GMm/(2a).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "sim/reference_problems.h"
#include "sim/world.h"
#include "solvers/registry.h"

using namespace partsim;

namespace {

void useRk4(World& w, double dt) {
  IntegratorOptions o;
  o.dt = dt;
  w.integrator = makeIntegrator("rk4", o);
  w.dt = dt;
}

// The return error after `periods` periods of rk4 at step period/steps.
double errorAfter(void (*build)(World&), double (*error)(const ParticleSystem&), double period,
                  int steps, double periods) {
  World w;
  build(w);
  useRk4(w, period / steps);
  w.advanceTo(periods * period);
  return error(w.particles);
}

double arenstorfErrorAfter(int steps, double periods = 1.0) {
  return errorAfter(reference::buildArenstorf, reference::arenstorfReturnError,
                    reference::kArenstorfPeriod, steps, periods);
}

double keplerErrorAfter(int steps) {
  return errorAfter(reference::buildKepler, reference::keplerReturnError, reference::kKeplerPeriod,
                    steps, 1.0);
}

}  // namespace

TEST(ReferenceOrbits, ArenstorfClosesAfterOnePeriod) {
  const double coarse = arenstorfErrorAfter(100000), fine = arenstorfErrorAfter(200000);
  std::printf("arenstorf return error: %.3e (T/1e5), %.3e (T/2e5)\n", coarse, fine);
  // The orbit starts 0.006 from the Moon at speed 2: equal steps need ~1e5 per period
  // (Hairer, Nørsett & Wanner §II.0 use adaptive ones). The ratio ≈ 2⁴ shows the error is
  // rk4's own, going to 0 as h⁴: a wrong period or force would leave a floor instead (an
  // error of 1e-10 in T alone gives |ẋ| · 1e-10, but a percent in μ gives ~1e-1).
  EXPECT_LT(fine, 1e-4);
  EXPECT_GT(coarse / fine, 12.0) << "rk4: fourth order";
  EXPECT_LT(coarse / fine, 20.0) << "rk4: fourth order";
  EXPECT_GT(arenstorfErrorAfter(100000, 0.5), 1.0) << "half way round it is far from the start";
}

TEST(ReferenceOrbits, KeplerClosesAfterOnePeriodWithItsClosedFormEnergy) {
  World w;
  reference::buildKepler(w);
  EXPECT_NEAR(w.energy(), -0.5, 1e-14);  // -GMm/(2a) with GM = m = a = 1
  const double coarse = keplerErrorAfter(20000), fine = keplerErrorAfter(40000);
  std::printf("kepler return error: %.3e (T/20000), %.3e (T/40000)\n", coarse, fine);
  EXPECT_LT(fine, 1e-6);
  EXPECT_GT(coarse / fine, 12.0) << "rk4: fourth order";
  EXPECT_LT(coarse / fine, 20.0) << "rk4: fourth order";
  // Half way round: the apoapsis r = a(1 + e) = 1.9, at 1/19 of the periapsis speed.
  World h;
  reference::buildKepler(h);
  useRk4(h, reference::kKeplerPeriod / 40000);
  h.advanceTo(0.5 * reference::kKeplerPeriod);
  EXPECT_NEAR(h.particles.x[3], -1.9, 1e-6);
  EXPECT_NEAR(std::abs(h.particles.v[4]), std::sqrt(19.0) / 19.0, 1e-6);
  EXPECT_LT(reference::keplerEnergyError(h), 1e-8);
}
