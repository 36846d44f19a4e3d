// study.cpp — the reference problems of `partsim study` and the runs over them. The physics
// is that of tests/test_integrators.cpp (oscillator, drag, orbit), plus a damped spring
// (closed form) and a stiff hanging chain (reference: rk4 at a step 1000x below the largest).
#include "app/study.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "core/error.h"
#include "core/stopwatch.h"
#include "sim/forces/attraction.h"
#include "sim/forces/spring.h"
#include "sim/forces/unary.h"
#include "sim/reference_problems.h"
#include "sim/world.h"
#include "solvers/implicit_euler.h"

namespace partsim {

namespace {

constexpr double kHuge = 1e6;  // an error above this counts as a blow-up

struct Problem {
  StudyProblemInfo info;
  double duration, quickDuration;
  double sample;  // the output interval: the largest dt; every smaller one divides it
  std::function<void(World&)> build;
  // The error at sample k (time k * sample) of the World's current state.
  std::function<double(const World&, long long)> error;
  bool energy = false;  // also measure the relative energy drift
};

// The oscillator, damped spring, drag projectile and orbit are sim/reference_problems.h.
using reference::buildDrag;
using reference::buildOrbit;
using reference::buildSpring;
using reference::dragError;
using reference::orbitRadiusError;
using reference::springError;

// ---- stiff hanging chain -------------------------------------------------------------
// 10 particles (m = 0.1) 0.1 m apart along x, the first pinned, joined by springs
// ks = 1e4, kd = 0.5, falling under gravity: ks h²/m = 10 at h = 0.01.
constexpr int kChainN = 10;
constexpr double kChainMass = 0.1, kChainKs = 1e4, kChainKd = 0.5, kChainRest = 0.1;

void buildChain(World& w) {
  std::vector<SpringDef> springs;
  for (int i = 0; i < kChainN; ++i) {
    ParticleInit p;
    p.x[0] = kChainRest * i;
    p.mass = kChainMass;
    p.pinned = i == 0;
    w.particles.add(p);
    if (i > 0)
      springs.push_back({static_cast<std::size_t>(i), static_cast<std::size_t>(i - 1), kChainKs,
                         kChainKd, kChainRest});
  }
  w.particles.addForce(std::make_unique<Gravity>(std::array<double, 3>{0, -9.81, 0}));
  w.particles.addForce(std::make_unique<DampedSprings>(std::move(springs)));
}

// Positions at every sample time from rk4 at step `sample / 1000`.
std::shared_ptr<std::vector<std::vector<double>>> chainReference(double sample, double duration) {
  auto ref = std::make_shared<std::vector<std::vector<double>>>();
  World w;
  buildChain(w);
  w.integrator = makeIntegrator("rk4");
  w.dt = sample / 1000;
  ref->push_back(w.particles.x);
  const auto n = std::llround(duration / sample);
  for (long long k = 1; k <= n; ++k) {
    w.advanceTo(static_cast<double>(k) * sample);
    ref->push_back(w.particles.x);
  }
  return ref;
}

std::vector<Problem> makeProblems(bool quick) {
  std::vector<Problem> p;
  const auto& info = studyProblems();
  p.push_back({info[0], 2.0, 1.0, 0.04, [](World& w) { buildSpring(w, 0.0); },
               [](const World& w, long long) { return springError(w.particles, 0.0); }});
  p.push_back({info[1], 2.0, 1.0, 0.04, [](World& w) { buildSpring(w, 1.0); },
               [](const World& w, long long) { return springError(w.particles, 1.0); }});
  p.push_back({info[2], 2.0, 1.0, 0.04, buildDrag,
               [](const World& w, long long) { return dragError(w.particles); }});
  p.push_back({info[3], 5.0, 1.0, 0.02, buildOrbit,
               [](const World& w, long long) { return orbitRadiusError(w.particles); }, true});
  const double chainSample = 0.01, chainDuration = quick ? 0.5 : 1.0;
  auto ref = chainReference(chainSample, chainDuration);
  p.push_back({info[4], 1.0, 0.5, chainSample, buildChain, [ref](const World& w, long long k) {
                 const auto& r = (*ref)[static_cast<std::size_t>(k)];
                 double e = 0.0;
                 for (std::size_t i = 0; i + 2 < r.size(); i += 3)
                   e = std::max(e,
                                std::hypot(w.particles.x[i] - r[i], w.particles.x[i + 1] - r[i + 1],
                                           w.particles.x[i + 2] - r[i + 2]));
                 return e;
               }});
  return p;
}

struct Run {
  double error = 0.0, seconds = 0.0, simulated = 0.0, drift = 0.0;
  long long evals = 0, cg = 0;
  bool stable = true;
  std::string note;
};

Run runOnce(const Problem& pb, const std::string& name, double dt, double tol, double duration) {
  World w;
  pb.build(w);
  IntegratorOptions o;
  o.dt = dt > 0 ? dt : pb.sample;
  o.tolerance = tol > 0 ? tol : o.tolerance;
  w.integrator = makeIntegrator(name, o);
  w.dt = o.dt;
  Run r;
  const double e0 = w.energy();
  // dopri5 is sampled 5x less often, so the sampling does not cap its steps at the
  // largest fixed dt (the error is still checked 10 times per simulated second or more).
  const long long stride = w.integrator->adaptive() ? 5 : 1;
  const auto n = std::llround(duration / pb.sample);
  try {
    for (long long k = stride; k <= n; k += stride) {
      const Stopwatch sw;
      w.advanceTo(static_cast<double>(k) * pb.sample);
      r.seconds += sw.seconds();
      r.simulated = w.particles.t;
      w.checkStable();
      const double e = pb.error(w, k);
      if (!std::isfinite(e) || e > kHuge) {
        r.stable = false;
        r.note = "error " + std::to_string(e) + " at t = " + std::to_string(w.particles.t);
        break;
      }
      r.error = std::max(r.error, e);
      if (pb.energy) r.drift = std::max(r.drift, std::abs(w.energy() - e0) / std::abs(e0));
    }
  } catch (const Error& e) {
    r.stable = false;
    r.note = e.what();
  }
  if (!r.stable) r.error = std::numeric_limits<double>::infinity();
  r.evals = w.integrator->derivEvals();
  if (const auto* ie = dynamic_cast<const ImplicitEuler*>(w.integrator.get()))
    r.cg = ie->cgIterations();
  return r;
}

}  // namespace

const std::vector<StudyProblemInfo>& studyProblems() {
  static const std::vector<StudyProblemInfo> p = {
      {"oscillator",
       "harmonic oscillator: m = 1 on a spring ks = 4π² (period 1 s) to a pinned particle, "
       "amplitude 0.5",
       "max over the run of |x - x(t)| and |v - v(t)|/ω vs the closed form (m)"},
      {"damped-spring", "the oscillator with spring damping kd = 1 (γ = 0.5 /s)",
       "max over the run of |x - x(t)| and |v - v(t)|/ω vs the closed form (m)"},
      {"drag", "projectile (m = 0.5) with gravity and linear drag k = 0.8",
       "max over the run of |x - x(t)| and |v - v(t)| vs the closed form"},
      {"orbit",
       "circular orbit: m = 1e-3 at r0 = 1 around a pinned M = 1, attraction k = 4π² (period "
       "1 s)",
       "max over the run of |r - r0| / r0; energy drift = max |E - E0| / |E0|"},
      {"stiff-chain",
       "10 particles (m = 0.1) hanging from a pinned one, springs ks = 1e4, kd = 0.5, under "
       "gravity (ks h²/m = 10 at h = 0.01)",
       "max over the run and the particles of |x - x_ref| (m); reference: rk4 at h = 1e-5 s"},
  };
  return p;
}

std::vector<StudyRow> runStudy(bool quick,
                               const std::function<void(int, int, const std::string&)>& progress) {
  const std::vector<Problem> problems = makeProblems(quick);
  std::vector<StudyRow> rows;
  const std::vector<int> halvings =
      quick ? std::vector<int>{2, 3, 4} : std::vector<int>{0, 1, 2, 3, 4};
  const std::vector<double> tolerances = quick ? std::vector<double>{1e-3, 1e-6, 1e-9}
                                               : std::vector<double>{1e-3, 1e-5, 1e-7, 1e-9, 1e-11};
  int k = 0;
  for (const Problem& pb : problems) {
    if (progress) progress(++k, static_cast<int>(problems.size()), pb.info.name);
    const double duration = quick ? pb.quickDuration : pb.duration;
    for (const std::string& name : integratorNames()) {
      const bool adaptive = makeIntegrator(name)->adaptive();
      const std::size_t count = adaptive ? tolerances.size() : halvings.size();
      for (std::size_t i = 0; i < count; ++i) {
        const double dt = adaptive ? 0.0 : pb.sample / std::ldexp(1.0, halvings[i]);
        const double tol = adaptive ? tolerances[i] : 0.0;
        std::vector<double> perSim;
        Run first;
        for (int rep = 0; rep < 3; ++rep) {
          Run r = runOnce(pb, name, dt, tol, duration);
          perSim.push_back(r.simulated > 0 ? r.seconds / r.simulated : 0.0);
          if (rep == 0) first = std::move(r);
        }
        std::sort(perSim.begin(), perSim.end());
        StudyRow row;
        row.problem = pb.info.name;
        row.integrator = name;
        row.dt = dt;
        row.tolerance = tol;
        row.error = first.error;
        row.secondsPerSimSecond = perSim[1];
        row.derivEvals = first.evals;
        row.cgIterations = first.cg;
        row.stable = first.stable;
        row.energyDrift = pb.energy && first.stable ? first.drift : -1.0;
        row.note = first.note;
        rows.push_back(std::move(row));
      }
    }
  }
  return rows;
}

}  // namespace partsim
