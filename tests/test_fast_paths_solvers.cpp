// test_fast_paths_solvers.cpp — the fast paths of src/solvers/fast/ against the reference
// steps: every explicit integrator run with fast::setEnabled(true) and (false) on the same
// system must end in bit-identical states (memcmp of x, v and t), and the switch must really
// change the path taken (a test double counts derivEval against accelEval calls).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "core/fast_paths.h"
#include "sim/forces/spring.h"
#include "sim/forces/unary.h"
#include "sim/particle_system.h"
#include "solvers/integrator.h"

using namespace partsim;

namespace {

// The explicit methods: the fixed-step ones and dopri5 (which has no fast path but must not
// notice the switch either).
const std::vector<std::string> kExplicit = {"euler",  "midpoint",         "rk4",
                                            "verlet", "symplectic-euler", "dopri5"};
// The ones with an in-place form (fast/in_place.h) and its accelEval calls per step.
int inPlaceEvalsPerStep(const std::string& method) {
  if (method == "rk4") return 4;
  if (method == "symplectic-euler") return 1;
  return 0;
}

// Sets the process-wide switch for one scope and restores it.
class FastPaths {
 public:
  explicit FastPaths(bool on) : was_(fast::detail::switchedOn.load()) { fast::setEnabled(on); }
  ~FastPaths() { fast::setEnabled(was_); }
  FastPaths(const FastPaths&) = delete;
  FastPaths& operator=(const FastPaths&) = delete;

 private:
  bool was_;
};

// A second-order system with the [x | v] layout of ode_system.h: m coupled, damped
// oscillators driven in time, a_i = -k x_i + c (x_{i+1} - x_i) - d v_i + g sin(3 t), so every
// stage's x, v and t enter the result. Counts derivEval and accelEval calls; offersHalves =
// false hides positions()/velocities() (then the integrators must copy, fast paths on or not).
class CountingOscillators final : public OdeSystem {
 public:
  CountingOscillators(std::size_t m, bool offersHalves)
      : x_(m), v_(m), offersHalves_(offersHalves) {
    for (std::size_t i = 0; i < m; ++i) {
      x_[i] = std::sin(0.7 * static_cast<double>(i) + 0.1);
      v_[i] = 0.3 * std::cos(1.3 * static_cast<double>(i));
    }
  }
  std::size_t dim() const override { return 2 * x_.size(); }
  void getState(double* out) const override {
    std::memcpy(out, x_.data(), x_.size() * sizeof(double));
    std::memcpy(out + x_.size(), v_.data(), v_.size() * sizeof(double));
  }
  void setState(const double* in, double t) override {
    std::memcpy(x_.data(), in, x_.size() * sizeof(double));
    std::memcpy(v_.data(), in + x_.size(), v_.size() * sizeof(double));
    t_ = t;
  }
  void derivEval(double* out) override {
    ++derivEvals;
    std::memcpy(out, v_.data(), v_.size() * sizeof(double));
    accel(out + v_.size());
  }
  double time() const override { return t_; }
  double* positions() override { return offersHalves_ ? x_.data() : nullptr; }
  double* velocities() override { return offersHalves_ ? v_.data() : nullptr; }
  void accelEval(double* out) override {
    ++accelEvals;
    accel(out);
  }
  void setTime(double t) override { t_ = t; }

  const std::vector<double>& x() const { return x_; }
  const std::vector<double>& v() const { return v_; }
  long long derivEvals = 0, accelEvals = 0;

 private:
  void accel(double* a) const {
    const std::size_t m = x_.size();
    const double drive = 0.5 * std::sin(3.0 * t_);
    for (std::size_t i = 0; i < m; ++i)
      a[i] = -4.0 * x_[i] + 1.5 * (x_[(i + 1) % m] - x_[i]) - 0.2 * v_[i] + drive;
  }

  std::vector<double> x_, v_;
  double t_ = 0.25;
  bool offersHalves_;
};

bool sameBits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}
bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

struct OscillatorRun {
  std::vector<double> x, v;
  double t = 0.0;
  long long derivEvals = 0, accelEvals = 0, integratorEvals = 0;
};

// 300 steps of h = 0.01 on 3·5000 components (more than one parallel range of the state).
OscillatorRun runOscillators(const std::string& method, bool fastOn, bool offersHalves) {
  const FastPaths scope(fastOn);
  CountingOscillators sys(3 * 5000, offersHalves);
  auto integrator = makeIntegrator(method);
  for (int k = 0; k < 300; ++k) integrator->step(sys, 0.01);
  return {sys.x(), sys.v(), sys.time(), sys.derivEvals, sys.accelEvals, integrator->derivEvals()};
}

}  // namespace

TEST(SolverFastPaths, InPlaceStepsGiveTheReferenceBitsOnASystemWithXAndVHalves) {
  for (const std::string& m : kExplicit) {
    const OscillatorRun ref = runOscillators(m, false, true);
    const OscillatorRun fast = runOscillators(m, true, true);
    EXPECT_TRUE(sameBits(ref.x, fast.x)) << m << ": positions differ";
    EXPECT_TRUE(sameBits(ref.v, fast.v)) << m << ": velocities differ";
    EXPECT_TRUE(sameBits(ref.t, fast.t)) << m << ": time differs";
    EXPECT_EQ(ref.integratorEvals, fast.integratorEvals) << m;  // the same cost measure
    // The reference path went through derivEval alone.
    EXPECT_EQ(ref.accelEvals, 0) << m;
    EXPECT_EQ(ref.derivEvals, ref.integratorEvals) << m;
  }
}

TEST(SolverFastPaths, TheSwitchSelectsTheInPlaceStepsOfRk4AndSymplecticEuler) {
  if (!fast::detail::environmentAllows()) GTEST_SKIP() << "PARTSIM_REFERENCE is set";
  for (const std::string& m : kExplicit) {
    const OscillatorRun fast = runOscillators(m, true, true);
    const int perStep = inPlaceEvalsPerStep(m);
    if (perStep > 0) {
      EXPECT_EQ(fast.derivEvals, 0) << m;
      EXPECT_EQ(fast.accelEvals, 300 * perStep) << m;
    } else {
      EXPECT_EQ(fast.accelEvals, 0) << m;
    }
    EXPECT_EQ(fast.integratorEvals, fast.derivEvals + fast.accelEvals) << m;
  }
}

TEST(SolverFastPaths, ASystemWithoutXAndVHalvesIsSteppedThroughTheReferencePath) {
  for (const std::string& m : kExplicit) {
    const OscillatorRun hidden = runOscillators(m, true, false);
    const OscillatorRun ref = runOscillators(m, false, true);
    EXPECT_EQ(hidden.accelEvals, 0) << m;
    EXPECT_TRUE(sameBits(hidden.x, ref.x)) << m;
    EXPECT_TRUE(sameBits(hidden.v, ref.v)) << m;
  }
}

namespace {

// A hanging chain: one pinned particle, 40 below it on damped springs, gravity and drag.
void buildChain(ParticleSystem& ps) {
  constexpr std::size_t kLinks = 40;
  std::vector<SpringDef> springs;
  for (std::size_t i = 0; i <= kLinks; ++i) {
    ParticleInit p;
    p.x[0] = 0.05 * static_cast<double>(i);
    p.x[1] = 1.0 - 0.01 * static_cast<double>(i * i % 7);
    p.v[2] = 0.1 * std::sin(static_cast<double>(i));
    p.mass = 0.1 + 0.01 * static_cast<double>(i % 3);
    p.pinned = i == 0;
    ps.add(p);
    if (i > 0) springs.push_back({i - 1, i, 200.0, 0.5, 0.05});
  }
  ps.addForce(std::make_unique<Gravity>(std::array<double, 3>{0, -9.81, 0}));
  ps.addForce(std::make_unique<ViscousDrag>(0.05));
  ps.addForce(std::make_unique<DampedSprings>(std::move(springs)));
}

}  // namespace

TEST(SolverFastPaths, EveryIntegratorGivesTheSameBitsOnAParticleSystemEitherWay) {
  std::vector<std::string> methods = kExplicit;
  if (makeIntegrator("implicit-euler")) methods.push_back("implicit-euler");
  for (const std::string& m : methods) {
    ParticleSystem a, b;
    buildChain(a);
    buildChain(b);
    auto ia = makeIntegrator(m), ib = makeIntegrator(m);
    {
      const FastPaths scope(false);
      for (int k = 0; k < 500; ++k) ia->step(a, 1e-3);
    }
    {
      const FastPaths scope(true);
      for (int k = 0; k < 500; ++k) ib->step(b, 1e-3);
    }
    EXPECT_TRUE(sameBits(a.x, b.x)) << m << ": positions differ";
    EXPECT_TRUE(sameBits(a.v, b.v)) << m << ": velocities differ";
    EXPECT_TRUE(sameBits(a.t, b.t)) << m << ": time differs";
    EXPECT_EQ(ia->derivEvals(), ib->derivEvals()) << m;
    EXPECT_GT(std::abs(a.x[3 * 40 + 1] - 1.0), 1e-3) << m << ": the chain did not move";
  }
}
