// study.cpp — the reference problems of `partsim study` and the runs over them. The physics
// is that of tests/test_integrators.cpp (oscillator, drag, orbit), plus a damped spring
// (closed form), a stiff hanging chain (reference: rk4 at a step 1000x below the largest),
// a cloth drape (reference: rk4 at a step 800x below the largest), the Arenstorf orbit
// (closed form: periodic) and the Kepler problem with e = 0.9 (closed-form energy). Each fine-step
// reference is checked by the same run at twice its step (StudyReference).
#include "app/study.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "app/timing_stats.h"
#include "core/error.h"
#include "core/stopwatch.h"
#include "sim/cloth.h"
#include "sim/forces/attraction.h"
#include "sim/forces/spring.h"
#include "sim/forces/unary.h"
#include "sim/reference_problems.h"
#include "sim/world.h"

namespace partsim {

namespace {

constexpr double kHuge = 1e6;  // an error above this counts as a blow-up

// The error of a state: `error` is what the tables and plots show; `max` (when >= 0) the
// largest node distance, for problems whose `error` is an RMS.
struct Sample {
  double error = 0.0, max = -1.0;
};

struct Problem {
  StudyProblemInfo info;
  double duration, quickDuration;
  double sample;  // the output interval: the largest dt; every smaller one divides it
  std::function<void(World&)> build;
  // The error at sample k (time k * sample) of the World's current state.
  std::function<Sample(const World&, long long)> error;
  bool energy = false;  // also measure the relative energy drift
  StudyReference reference{};
  // dopri5's tolerances (full, quick) where the common sweep goes below what the problem's
  // fine-step reference resolves (docs/notes-app.md, study.cpp).
  std::vector<double> tolerances{}, quickTolerances{};
  // --quick's halvings of `sample` where the common {2, 3, 4} would be slow (a large problem:
  // each run is timed 5 times).
  std::vector<int> quickHalvings{};
};

// The oscillator, damped spring, drag projectile and orbit are sim/reference_problems.h.
using reference::buildDrag;
using reference::buildOrbit;
using reference::buildSpring;
using reference::dragError;
using reference::kArenstorfPeriod;
using reference::kKeplerPeriod;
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

// ---- cloth drape --------------------------------------------------------------------
// A 12 x 12 cloth (1 m square, 0.25 kg) held horizontally at y = 1 by the two corners of
// its far edge, released under gravity with light air drag: it falls and swings down into
// a hanging drape. Structural ks = 40 N/m (ω_max ≈ sqrt(8 ks / m) ≈ 430 rad/s), so the
// explicit methods are unstable at the largest steps and stable at the small ones.
constexpr int kClothN = 12;

void buildClothDrape(World& w) {
  ClothParams p;
  p.origin = {-0.5, 1.0, 0.5};
  p.u = {1.0, 0.0, 0.0};
  p.v = {0.0, 0.0, -1.0};
  p.nu = p.nv = kClothN;
  p.mass = 0.25;
  p.structural = {40.0, 0.02};
  p.shear = {10.0, 0.01};
  p.bend = {2.0, 0.002};
  p.pins = {{0, kClothN - 1}, {kClothN - 1, kClothN - 1}};
  ClothBuild b = buildCloth(w.particles, p);
  w.particles.addForce(std::make_unique<Gravity>(std::array<double, 3>{0, -9.81, 0}));
  w.particles.addForce(std::make_unique<ViscousDrag>(5e-4));
  for (auto* springs : {&b.structural, &b.shear, &b.bend})
    w.particles.addForce(std::make_unique<DampedSprings>(std::move(*springs)));
}

using Positions = std::vector<std::vector<double>>;  // x of every particle at each sample

// Positions at every sample time (0 .. duration) from `method` at step h.
Positions fineRun(const std::function<void(World&)>& build, const std::string& method, double h,
                  double sample, double duration) {
  Positions out;
  World w;
  build(w);
  w.integrator = makeIntegrator(method);
  w.dt = h;
  out.push_back(w.particles.x);
  const auto n = std::llround(duration / sample);
  for (long long k = 1; k <= n; ++k) {
    w.advanceTo(static_cast<double>(k) * sample);
    w.checkStable();
    out.push_back(w.particles.x);
  }
  return out;
}

// Node distances |a_i - b_i| over the particles: RMS and max.
Sample distance(const std::vector<double>& a, const std::vector<double>& b, bool rms) {
  double sum = 0.0, mx = 0.0;
  for (std::size_t i = 0; i + 2 < a.size(); i += 3) {
    const double d = std::hypot(a[i] - b[i], a[i + 1] - b[i + 1], a[i + 2] - b[i + 2]);
    sum += d * d;
    mx = std::max(mx, d);
  }
  const double n = static_cast<double>(a.size() / 3);
  return rms ? Sample{std::sqrt(sum / n), mx} : Sample{mx, -1.0};
}

// The reference of a fine-step problem: `method` at step h, and its check: the same at 2h,
// compared with it in the problem's own error measure (max over the samples).
std::shared_ptr<Positions> fineReference(const std::function<void(World&)>& build,
                                         const std::string& method, double h, double sample,
                                         double duration, bool rms, StudyReference& info) {
  auto ref = std::make_shared<Positions>(fineRun(build, method, h, sample, duration));
  const Positions check = fineRun(build, method, 2 * h, sample, duration);
  info.method = method;
  info.dt = h;
  info.checkDt = 2 * h;
  info.checkDifference = 0.0;
  for (std::size_t k = 0; k < ref->size(); ++k)
    info.checkDifference = std::max(info.checkDifference, distance(check[k], (*ref)[k], rms).error);
  return ref;
}

// The constrained problems (sim/constraints.h), info[6 ..]: the pendulum from 90° against its
// closed form under each method and as a stiff spring (the penalty alternative), the bead's
// distance off its wire, the double pendulum's energy.
void addConstraintProblems(std::vector<Problem>& p, const std::vector<StudyProblemInfo>& info) {
  using reference::buildBead;
  using reference::buildDoublePendulum;
  using reference::buildPendulum;
  const auto pendulum = [](const World& w, long long) {
    return Sample{reference::pendulumError(w.particles), -1.0};
  };
  const auto offWire = [](const World& w, long long) {
    return Sample{reference::beadOffWire(w.particles), -1.0};
  };
  constexpr auto kLagrange = ConstraintMethod::Lagrange, kProjection = ConstraintMethod::Projection;
  std::size_t i = 6;
  p.push_back(
      {info[i++], 2.4, 1.2, 0.04, [=](World& w) { buildPendulum(w, kLagrange); }, pendulum});
  p.push_back(
      {info[i++], 2.4, 1.2, 0.04, [=](World& w) { buildPendulum(w, kProjection); }, pendulum});
  for (double ks : {1e4, 1e6})
    p.push_back(
        {info[i++], 2.4, 1.2, 0.04, [=](World& w) { buildPendulum(w, kLagrange, ks); }, pendulum});
  for (ConstraintMethod m : {kLagrange, kProjection})
    p.push_back({info[i++], 10.0, 2.0, 0.04, [=](World& w) { buildBead(w, m); }, offWire, true});
  p.push_back({info[i++], 10.0, 2.0, 0.04, [=](World& w) { buildDoublePendulum(w, kLagrange); },
               [](const World& w, long long) {  // the rods' largest |C|; the energy drift too
                 return Sample{w.particles.constraints()->violation(w.particles), -1.0};
               },
               true});
}

std::vector<Problem> makeProblems(bool quick) {
  std::vector<Problem> p;
  const auto& info = studyProblems();
  const auto closed = [](double e) { return Sample{e, -1.0}; };
  p.push_back({info[0], 2.0, 1.0, 0.04, [](World& w) { buildSpring(w, 0.0); },
               [=](const World& w, long long) { return closed(springError(w.particles, 0.0)); }});
  p.push_back({info[1], 2.0, 1.0, 0.04, [](World& w) { buildSpring(w, 1.0); },
               [=](const World& w, long long) { return closed(springError(w.particles, 1.0)); }});
  p.push_back({info[2], 2.0, 1.0, 0.04, buildDrag,
               [=](const World& w, long long) { return closed(dragError(w.particles)); }});
  p.push_back({info[3], 5.0, 1.0, 0.02, buildOrbit,
               [=](const World& w, long long) { return closed(orbitRadiusError(w.particles)); },
               true});
  StudyReference chainInfo;
  const double chainSample = 0.01, chainDuration = quick ? 0.5 : 1.0;
  auto chainRef = fineReference(buildChain, "rk4", chainSample / 1000, chainSample, chainDuration,
                                false, chainInfo);
  p.push_back({info[4], 1.0, 0.5, chainSample, buildChain, [chainRef](const World& w, long long k) {
                 return distance(w.particles.x, (*chainRef)[static_cast<std::size_t>(k)], false);
               }});
  p.back().reference = chainInfo;
  StudyReference clothInfo;
  const double clothSample = 0.01, clothDuration = quick ? 0.5 : 1.0;
  auto clothRef = fineReference(buildClothDrape, "rk4", clothSample / 800, clothSample,
                                clothDuration, true, clothInfo);
  p.push_back(
      {info[5], 1.0, 0.5, clothSample, buildClothDrape, [clothRef](const World& w, long long k) {
         return distance(w.particles.x, (*clothRef)[static_cast<std::size_t>(k)], true);
       }});
  p.back().reference = clothInfo;
  p.back().tolerances = {1e-1, 1e-3, 1e-5, 1e-7, 1e-9};
  p.back().quickHalvings = {1, 2, 3};  // 0.005 … 0.00125 s: half the cost of 0.0025 … 0.000625
  addConstraintProblems(p, info);
  // Arenstorf: one period (also --quick: the closed form is the return to the start at T);
  // the error is measured at t = T only. Equal steps of T/4000 … T/64000.
  p.push_back({info[13], kArenstorfPeriod, kArenstorfPeriod, kArenstorfPeriod / 4000,
               reference::buildArenstorf, [=](const World& w, long long) {
                 const bool atT = std::abs(w.particles.t - kArenstorfPeriod) < 1e-9;
                 return closed(atT ? reference::arenstorfReturnError(w.particles) : 0.0);
               }});
  p.back().quickHalvings = {0, 1, 2};  // T/4000 … T/16000
  // Kepler e = 0.9: the energy error against -GMm/(2a), max over 10 periods (quick: 2).
  p.push_back({info[14], 10 * kKeplerPeriod, 2 * kKeplerPeriod, kKeplerPeriod / 1000,
               reference::buildKepler,
               [=](const World& w, long long) { return closed(reference::keplerEnergyError(w)); }});
  p.back().quickHalvings = {0, 1, 2};  // T/1000 … T/4000
  for (std::size_t i = 0; i < p.size(); ++i) p[i].reference.problem = info[i].name;
  return p;
}

struct Run {
  double error = 0.0, maxError = -1.0, seconds = 0.0, simulated = 0.0, drift = 0.0;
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
      const Sample sample = pb.error(w, k);
      const double e = sample.error;
      if (!std::isfinite(e) || e > kHuge) {
        r.stable = false;
        r.note = "error " + std::to_string(e) + " at t = " + std::to_string(w.particles.t);
        break;
      }
      r.error = std::max(r.error, e);
      if (sample.max >= 0) r.maxError = std::max(r.maxError, sample.max);
      if (pb.energy) r.drift = std::max(r.drift, std::abs(w.energy() - e0) / std::abs(e0));
    }
  } catch (const Error& e) {
    r.stable = false;
    r.note = e.what();
  }
  if (!r.stable) r.error = std::numeric_limits<double>::infinity();
  r.evals = w.integrator->derivEvals();
  r.cg = w.integrator->linearSolveIterations();
  return r;
}

// One row of the table: the run timed kMinTimedRuns times (the median, min and max kept),
// the error and counts of the first.
StudyRow studyRow(const Problem& pb, const std::string& name, double dt, double tol,
                  double duration) {
  Run first;
  bool haveFirst = false;
  const TimingStats t = timeRepeated(kMinTimedRuns, [&] {
    Run r = runOnce(pb, name, dt, tol, duration);
    const double perSim = r.simulated > 0 ? r.seconds / r.simulated : 0.0;
    if (!haveFirst) first = std::move(r);
    haveFirst = true;
    return perSim;
  });
  StudyRow row;
  row.problem = pb.info.name;
  row.integrator = name;
  row.dt = dt;
  row.tolerance = tol;
  row.error = first.error;
  row.secondsPerSimSecond = t.median;
  row.secondsMin = t.min;
  row.secondsMax = t.max;
  row.timedRuns = t.runs;
  row.simulated = first.simulated;
  row.derivEvals = first.evals;
  row.cgIterations = first.cg;
  row.stable = first.stable;
  row.energyDrift = pb.energy && first.stable ? first.drift : -1.0;
  row.maxError = first.stable ? first.maxError : -1.0;
  row.note = first.note;
  return row;
}

}  // namespace

const std::vector<StudyProblemInfo>& studyProblems() {
  static const std::vector<StudyProblemInfo> p = {
      {"oscillator",
       "harmonic oscillator: m = 1 on a spring ks = 4π² (period 1 s) to a pinned particle, "
       "amplitude 0.5",
       "max over the run of |x - x(t)| and |v - v(t)|/ω vs the closed form (m)",
       "max over the run of |x − x(t)|, |v − v(t)|/ω (m)"},
      {"damped-spring", "the oscillator with spring damping kd = 1 (γ = 0.5 /s)",
       "max over the run of |x - x(t)| and |v - v(t)|/ω vs the closed form (m)",
       "max over the run of |x − x(t)|, |v − v(t)|/ω (m)"},
      {"drag", "projectile (m = 0.5) with gravity and linear drag k = 0.8",
       "max over the run of |x - x(t)| and |v - v(t)| vs the closed form",
       "max over the run of |x − x(t)| (m), |v − v(t)| (m/s)"},
      {"orbit",
       "circular orbit: m = 1e-3 at r0 = 1 around a pinned M = 1, attraction k = 4π² (period "
       "1 s)",
       "max over the run of |r - r0| / r0; energy drift = max |E - E0| / |E0|",
       "max |r − r₀| / r₀ over the run (relative)"},
      {"stiff-chain",
       "10 particles (m = 0.1) hanging from a pinned one, springs ks = 1e4, kd = 0.5, under "
       "gravity (ks h²/m = 10 at h = 0.01)",
       "max over the run and the particles of |x - x_ref| (m); reference: rk4 at h = 1e-5 s",
       "max over the run and the particles of |x − x_ref| (m)"},
      {"cloth-drape",
       "a 12x12 cloth (1 m square, 0.25 kg; structural, shear and bend springs, ks = 40, 10, "
       "2 N/m) held by two corners, falling and swinging under gravity with air drag",
       "max over the run of the RMS over the nodes of |x - x_ref| (m; the Markdown also gives "
       "the largest node distance); reference: rk4 at h = 1.25e-5 s",
       "max over the run of the RMS over the nodes of |x − x_ref| (m)"},
      {"pendulum-lagrange",
       "pendulum (m = 1, L = 1, g = 9.81) released from 90°, a pivot constraint kept by Lagrange "
       "multipliers (ks = 100, kd = 20); period 2.367842 s",
       "max over the run of |x - x(t)| vs the closed form θ = 2 arcsin(k sn(K - ωt | k)) (m)",
       "max over the run of |x − x(t)| (m)"},
      {"pendulum-projection", "the pendulum, its constraint kept by projection after each step",
       "max over the run of |x - x(t)| vs the closed form (m)",
       "max over the run of |x − x(t)| (m)"},
      {"pendulum-spring-1e4",
       "the pendulum on a stiff spring ks = 1e4 N/m instead of a constraint (the penalty method)",
       "max over the run of |x - x(t)| vs the closed form (m)",
       "max over the run of |x − x(t)| (m)"},
      {"pendulum-spring-1e6", "the pendulum on a spring ks = 1e6 N/m",
       "max over the run of |x - x(t)| vs the closed form (m)",
       "max over the run of |x − x(t)| (m)"},
      {"bead-lagrange",
       "bead (m = 0.1) on a vertical circular wire of radius 0.8 released from 90°, Lagrange "
       "multipliers (E0 = m g R above the wire's lowest point)",
       "max over the run of the distance off the wire (m); energy drift = max |E - E0| / |E0|",
       "max over the run of the distance off the wire (m)"},
      {"bead-projection", "the bead on its wire, kept by projection",
       "max over the run of the distance off the wire (m); energy drift = max |E - E0| / |E0|",
       "max over the run of the distance off the wire (m)"},
      {"double-pendulum",
       "double pendulum (two m = 1 on rods of 1 m) released from the horizontal (chaotic), "
       "Lagrange multipliers (E0 = 39.24 J above the hanging rest state)",
       "max over the run of the rods' |C| (m); energy drift = max |E - E0| / |E0|",
       "max over the run of the rods' |C| (m)"},
      {"arenstorf",
       "Arenstorf orbit: the restricted three-body problem (Earth-Moon, mu = 0.012277471) in the "
       "rotating frame, periodic with T = 17.0652165601579625588917206249, passing 0.006 from "
       "the Moon",
       "max(|x(T) - x0|, |v(T) - v0|) after one period (closed form: 0)",
       "max(|x(T) − x₀|, |v(T) − v₀|) after one period (length units)"},
      {"kepler-e0.9",
       "Kepler orbit of eccentricity 0.9 (GM = 1, a = 1, period 2π) from the periapsis r = 0.1, "
       "10 periods",
       "max over the run of |E - E_exact| / |E_exact|, E_exact = -GMm/(2a) = -0.5 (long-time "
       "energy error)",
       "max |E − E_exact| / |E_exact| over the run (relative)"},
  };
  return p;
}

StudyResult runStudy(bool quick,
                     const std::function<void(int, int, const std::string&)>& progress) {
  const std::vector<Problem> problems = makeProblems(quick);
  StudyResult result;
  for (const Problem& pb : problems) result.references.push_back(pb.reference);
  const std::vector<int> commonHalvings =
      quick ? std::vector<int>{2, 3, 4} : std::vector<int>{0, 1, 2, 3, 4};
  const std::vector<double> commonTolerances =
      quick ? std::vector<double>{1e-3, 1e-6, 1e-9}
            : std::vector<double>{1e-3, 1e-5, 1e-7, 1e-9, 1e-11};
  int k = 0;
  for (const Problem& pb : problems) {
    if (progress) progress(++k, static_cast<int>(problems.size()), pb.info.name);
    const double duration = quick ? pb.quickDuration : pb.duration;
    result.durations.push_back(duration);
    const std::vector<double>& own = quick ? pb.quickTolerances : pb.tolerances;
    const std::vector<double>& tolerances = own.empty() ? commonTolerances : own;
    const std::vector<int>& halvings =
        quick && !pb.quickHalvings.empty() ? pb.quickHalvings : commonHalvings;
    for (const std::string& name : integratorNames()) {
      const bool adaptive = makeIntegrator(name)->adaptive();
      const std::size_t count = adaptive ? tolerances.size() : halvings.size();
      for (std::size_t i = 0; i < count; ++i) {
        const double dt = adaptive ? 0.0 : pb.sample / std::ldexp(1.0, halvings[i]);
        const double tol = adaptive ? tolerances[i] : 0.0;
        result.rows.push_back(studyRow(pb, name, dt, tol, duration));
      }
    }
  }
  return result;
}

}  // namespace partsim
