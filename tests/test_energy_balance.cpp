// The energy balance E(t) - E(0) - W_nc(t) (World::EnergyBalance): the work of the
// non-conservative forces against closed forms (a damped oscillator, a particle falling with
// linear drag, a bounce with restitution e, a particle sliding to rest under friction), the
// balance near zero where the plain drift is large, and every force's work counted.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "scene/world_builder.h"
#include "sim/reference_problems.h"
#include "sim/world.h"
#include "solvers/registry.h"
#include "test_helpers.h"

using namespace partsim;
using testutil::kHead;
using testutil::worldOf;
namespace fs = std::filesystem;

namespace {

void useIntegrator(World& w, const std::string& method, double dt) {
  IntegratorOptions o;
  o.dt = dt;
  w.integrator = makeIntegrator(method, o);
  w.dt = dt;
}

double balanceOf(const World& w, double e0) {
  const World::EnergyBalance* b = w.energyBalance();
  return w.energy() - e0 - (b ? b->work() : 0.0);
}

// The damped oscillator of reference_problems.h: W_nc(t) = E_exact(t) - E(0), E_exact from
// its closed-form x(t), v(t) (m = 1, ks = ω²).
double oscillatorWork(double kd, double t) {
  const double w0 = reference::kSpringOmega, a = reference::kSpringAmplitude;
  const double g = kd / 2, wd = std::sqrt(w0 * w0 - g * g), decay = std::exp(-g * t);
  const double dx = decay * (a * std::cos(wd * t) + g * a / wd * std::sin(wd * t));
  const double v = -a * (w0 * w0 / wd) * decay * std::sin(wd * t);
  return 0.5 * v * v + 0.5 * w0 * w0 * dx * dx - 0.5 * w0 * w0 * a * a;
}

double oscillatorWorkError(double dt) {
  constexpr double kd = 0.8, t = 2.0;
  World w;
  reference::buildSpring(w, kd);
  useIntegrator(w, "rk4", dt);
  w.trackEnergyBalance();
  w.advanceTo(t);
  return std::abs(w.energyBalance()->forceWork - oscillatorWork(kd, t));
}

}  // namespace

TEST(EnergyBalance, DampedOscillatorWorkMatchesClosedFormAtSecondOrder) {
  const double exact = oscillatorWork(0.8, 2.0);  // about -3.9 J of the 4.93 J
  ASSERT_LT(exact, -3.0);
  const double coarse = oscillatorWorkError(2e-3), fine = oscillatorWorkError(1e-3);
  // Trapezoidal rule: error ≈ h²/12 ∫|P''| dt with P = -kd v², |P''| ≲ 2 kd (Aω)² ω² ≈ 600 W/s².
  EXPECT_LT(fine, 1e-4 * std::abs(exact));
  EXPECT_GT(coarse / fine, 3.5) << "the quadrature should be second order";
  EXPECT_LT(coarse / fine, 4.5);
}

TEST(EnergyBalance, FallingParticleDragWorkMatchesClosedForm) {
  // reference::buildDrag: m = 0.5, k = 0.8, v0 = (3, 12, -1), g = (0, -9.81, 0).
  // v(t) = v∞ + (v0 - v∞) e^{-t/τ}, so W_drag = -k ∫|v|² dt =
  //   -k [|v∞|² t + 2 v∞·(v0 - v∞) τ (1 - e^{-t/τ}) + |v0 - v∞|² τ/2 (1 - e^{-2t/τ})].
  constexpr double m = 0.5, k = 0.8, tau = m / k, t = 3.0;
  const double v0[3] = {3, 12, -1}, vinf[3] = {0, -9.81 * tau, 0};
  double a = 0, b = 0, c = 0;
  for (int i = 0; i < 3; ++i) {
    a += vinf[i] * vinf[i];
    b += vinf[i] * (v0[i] - vinf[i]);
    c += (v0[i] - vinf[i]) * (v0[i] - vinf[i]);
  }
  const double exact = -k * (a * t + 2 * b * tau * (1 - std::exp(-t / tau)) +
                             c * tau / 2 * (1 - std::exp(-2 * t / tau)));
  World w;
  reference::buildDrag(w);
  useIntegrator(w, "rk4", 1e-3);
  const double e0 = w.energy();
  w.trackEnergyBalance();
  ASSERT_NE(w.energyBalance(), nullptr);
  w.advanceTo(t);
  EXPECT_NEAR(w.energyBalance()->forceWork, exact, 1e-6 * std::abs(exact));
  EXPECT_EQ(w.energyBalance()->collisionWork, 0.0);
  // The plain drift is large (drag took most of the energy); the balance is the error.
  EXPECT_GT(std::abs(w.energy() - e0), 0.5 * std::abs(exact));
  EXPECT_LT(std::abs(balanceOf(w, e0)), 1e-6 * std::abs(exact));
}

TEST(EnergyBalance, ConservativeSceneTracksNothing) {
  World w;
  reference::buildSpring(w, 0.0);  // kd = 0: no non-conservative force, no collider
  useIntegrator(w, "rk4", 1e-3);
  w.trackEnergyBalance();
  EXPECT_EQ(w.energyBalance(), nullptr);
}

namespace {

// Two particles on a damped spring under gravity, drag, a gusty wind and a vortex: every
// non-conservative force of the force table. `without` drops the one of that name.
std::string forcesScene(const std::string& without) {
  std::string s =
      kHead +
      "[solver]\nintegrator = \"rk4\"\ndt = 0.0005\n"
      "[[particle]]\nposition = [0.3, 1.0, 0.0]\nvelocity = [0.0, 0.5, 1.0]\nmass = 0.2\n"
      "[[particle]]\nposition = [0.6, 1.2, 0.1]\nvelocity = [-1.0, 0.0, 0.0]\nmass = 0.3\n"
      "[[force]]\ntype = \"gravity\"\ng = [0.0, -9.81, 0.0]\n";
  if (without != "spring") s += "[[spring]]\na = 0\nb = 1\nks = 50.0\nkd = 0.4\nrest = 0.2\n";
  if (without != "drag") s += "[[force]]\ntype = \"drag\"\nk = 0.05\n";
  if (without != "wind")
    s += "[[force]]\ntype = \"wind\"\nvelocity = [1.0, 0.0, 0.5]\nk = 0.05\nturbulence = 0.8\n";
  if (without != "vortex")
    s += "[[force]]\ntype = \"vortex\"\ncenter = [0.0, 0.0, 0.0]\nstrength = 2.0\ncore = 0.2\n"
         "pull = 0.5\n";
  return s;
}

}  // namespace

TEST(EnergyBalance, EveryNonConservativeForceIsCounted) {
  constexpr double t = 2.0, tol = 1e-5;  // J, of |W_nc| ≈ 29 J (trapezoidal rule, h = 0.5 ms)
  auto all = worldOf(forcesScene(""));
  const double e0 = all->energy();
  all->trackEnergyBalance();
  all->advanceTo(t);
  EXPECT_LT(std::abs(balanceOf(*all, e0)), tol) << "W_nc " << all->energyBalance()->work();
  // Without any one of the forces, E(t) - E(0) differs from the full scene's by far more
  // than the tolerance: that force's work, which W_nc must hold for the balance to close.
  const double changeAll = all->energy() - e0;
  for (const char* name : {"spring", "drag", "wind", "vortex"}) {
    auto w = worldOf(forcesScene(name));
    const double e = w->energy();
    w->advanceTo(t);
    EXPECT_GT(std::abs(changeAll - (w->energy() - e)), 1000 * tol) << name;
  }
}

TEST(EnergyBalance, BounceLosesOneMinusESquaredOfTheImpactEnergy) {
  // Dropped from 1 m onto a plane with restitution e = 0.5: the impact takes (1 - e²) m g h;
  // by t = 0.6 s it has bounced (impact at 0.4515 s) and rises for another 0.23 s.
  auto w = worldOf(kHead +
                   "[solver]\nintegrator = \"rk4\"\ndt = 0.0001\n"
                   "[[particle]]\nposition = [0.0, 1.0, 0.0]\nmass = 0.5\n"
                   "[[force]]\ntype = \"gravity\"\ng = [0.0, -9.81, 0.0]\n"
                   "[[collider]]\ntype = \"plane\"\nrestitution = 0.5\nfriction = 0.0\n");
  const double e0 = w->energy(), expected = -(1 - 0.25) * 0.5 * 9.81 * 1.0;
  w->trackEnergyBalance();
  w->advanceTo(0.6);
  ASSERT_GT(w->particles.v[1], 0.0) << "should be rising after the bounce";
  const World::EnergyBalance& b = *w->energyBalance();
  EXPECT_NEAR(b.collisionWork, expected, 0.01 * std::abs(expected));
  EXPECT_LT(std::abs(balanceOf(*w, e0)), 0.01 * std::abs(expected));
}

TEST(EnergyBalance, FrictionTakesTheSlidingParticlesKineticEnergy) {
  // On the plane at 2 m/s with friction μ = 0.3: it stops after v0/(μ g) = 0.68 s, the
  // resting contact's friction having taken all of ½ m v0² = 1 J.
  auto w = worldOf(kHead +
                   "[solver]\nintegrator = \"symplectic-euler\"\ndt = 0.0005\n"
                   "[[particle]]\nposition = [0.0, 0.0, 0.0]\nvelocity = [2.0, 0.0, 0.0]\n"
                   "mass = 0.5\n"
                   "[[force]]\ntype = \"gravity\"\ng = [0.0, -9.81, 0.0]\n"
                   "[[collider]]\ntype = \"plane\"\nrestitution = 0.0\nfriction = 0.3\n");
  const double e0 = w->energy();
  w->trackEnergyBalance();
  w->advanceTo(1.0);
  ASSERT_LT(std::abs(w->particles.v[0]), 1e-3) << "should have stopped";
  const World::EnergyBalance& b = *w->energyBalance();
  EXPECT_NEAR(b.work(), -1.0, 0.02);
  EXPECT_LT(std::abs(balanceOf(*w, e0)), 0.02);
}

TEST(EnergyBalance, EmittersAndVelocityFieldsMakeItNotMeaningful) {
  auto emitting = worldOf(kHead +
                          "[[force]]\ntype = \"drag\"\nk = 0.1\n"
                          "[[emitter]]\nposition = [0.0, 0.0, 0.0]\nrate = 100.0\n");
  EXPECT_FALSE(emitting->energyBalanceMeaningful());
  emitting->trackEnergyBalance();
  EXPECT_EQ(emitting->energyBalance(), nullptr);  // nothing allocated, nothing runs
  auto withDrag = worldOf(kHead +
                          "[[particle]]\nposition = [0.0, 1.0, 0.0]\n"
                          "[[force]]\ntype = \"drag\"\nk = 0.1\n");
  EXPECT_TRUE(withDrag->energyBalanceMeaningful());
  withDrag->trackEnergyBalance();
  EXPECT_NE(withDrag->energyBalance(), nullptr);
}

TEST(EnergyBalance, TheRunSummaryPrintsTheBalanceNotTheDrift) {
  // reference::buildDrag's projectile as a scene: drag takes most of its energy in 3 s, so
  // E - E0 is large while the balance is rk4's and the trapezoidal rule's error.
  const fs::path dir = testutil::freshDir("energy_balance_summary");
  const std::string scene = testutil::writeFile(
      dir / "drag.toml", kHead +
                             "duration = 3.0\nfps = 10\n[solver]\nintegrator = \"rk4\"\n"
                             "dt = 0.001\n[[particle]]\nposition = [0.0, 0.0, 0.0]\n"
                             "velocity = [3.0, 12.0, -1.0]\nmass = 0.5\n"
                             "[[force]]\ntype = \"gravity\"\ng = [0.0, -9.81, 0.0]\n"
                             "[[force]]\ntype = \"drag\"\nk = 0.8\n");
  const testutil::CliResult r = testutil::run("simulate " + scene + " --quiet");
  ASSERT_EQ(r.status, 0) << r.out;
  double e0 = 0, e1 = 0, balance = 1;
  const auto at = r.out.find("energy     ");
  ASSERT_NE(at, std::string::npos) << r.out;
  ASSERT_EQ(std::sscanf(r.out.c_str() + at, "energy %lf J -> %lf J", &e0, &e1), 2) << r.out;
  const auto b = r.out.find("E - E0 - W_nc = ");
  ASSERT_NE(b, std::string::npos) << r.out;
  ASSERT_EQ(std::sscanf(r.out.c_str() + b, "E - E0 - W_nc = %lf J", &balance), 1) << r.out;
  EXPECT_GT(std::abs(e1 - e0), 0.3 * std::abs(e0)) << r.out;  // the drift is large
  EXPECT_LT(std::abs(balance), 1e-6 * std::abs(e1 - e0)) << r.out;
  EXPECT_EQ(r.out.find("drift"), std::string::npos) << r.out;
}
