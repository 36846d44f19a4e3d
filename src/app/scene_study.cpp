// scene_study.cpp — `partsim study SCENE.toml` (scene_study.h).
//
// Error norm: at each output frame, the RMS over the moving (unpinned) particles present in
// both runs (matched by id) of |x − x_ref|; a run's error is the worst frame's RMS
// (error_rms, what --tolerance bounds), and error_max the largest single distance.
// Reference: rk4 at 1/8 of the smallest step of the sweep (a whole number of steps per
// frame), checked by rk4 at twice that step: their distance, in the same norm, estimates
// the reference's own error (an upper estimate: the finer run's error is about that
// distance / (2^p − 1) for a method converging at order p). rk4 unstable there: 4x finer,
// then the scene's own integrator. The check unstable, or its distance above a tenth of
// --tolerance: the reference is refined once more (h/2) and compared with the first.
#include "app/scene_study.h"

#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <numeric>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "app/interrupt.h"
#include "app/study_plot.h"
#include "app/timing_stats.h"
#include "core/error.h"
#include "core/stopwatch.h"
#include "scene/overrides.h"
#include "scene/world_builder.h"

namespace partsim {

namespace {

namespace fs = std::filesystem;

constexpr double kHuge = 1e6;          // m: a position error above this is a blow-up
constexpr double kRepeatBelow = 0.25;  // s: runs faster than this are timed again (median)
constexpr double kRepeatTotal = 0.5;   // s: ... about this much stepping in all
constexpr int kMaxRepeats = 15;
constexpr double kRunBudget = 30;       // s of stepping: a run that takes longer is stopped
constexpr int kReferenceFactor = 8;     // the reference step: the smallest swept step / 8
constexpr double kDefaultDuration = 2;  // s: study at most this much of the scene by default
constexpr double kQuickDuration = 0.5;

struct Interrupted {};
struct OverBudget {};

// The moving particles of one frame, ascending id.
struct FrameState {
  std::vector<std::uint64_t> id;
  std::vector<double> x;
};
using Trajectory = std::vector<FrameState>;  // frames 1 .. N-1 (frame 0 is the same for all)

void snapshot(const ParticleSystem& ps, FrameState& out) {
  out.id.clear();
  out.x.clear();
  bool sorted = true;
  for (std::size_t i = 0; i < ps.count(); ++i) {
    if (ps.invMass[i] <= 0.0) continue;  // pinned: never moves, no error
    if (!out.id.empty() && ps.id[i] < out.id.back()) sorted = false;
    out.id.push_back(ps.id[i]);
    out.x.insert(out.x.end(), &ps.x[3 * i], &ps.x[3 * i] + 3);
  }
  if (sorted) return;  // the World keeps ids ascending; sort defensively if not
  std::vector<std::size_t> order(out.id.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](auto a, auto b) { return out.id[a] < out.id[b]; });
  FrameState s;
  for (auto k : order) {
    s.id.push_back(out.id[k]);
    s.x.insert(s.x.end(), &out.x[3 * k], &out.x[3 * k] + 3);
  }
  out = std::move(s);
}

struct FrameError {
  double rms = 0.0, max = 0.0;
  long long matched = 0, reference = 0;
};

FrameError compare(const FrameState& a, const FrameState& ref) {
  FrameError e;
  e.reference = static_cast<long long>(ref.id.size());
  double sum = 0.0;
  std::size_t i = 0, j = 0;
  while (i < a.id.size() && j < ref.id.size()) {
    if (a.id[i] < ref.id[j]) {
      ++i;
    } else if (ref.id[j] < a.id[i]) {
      ++j;
    } else {
      const double* p = &a.x[3 * i];
      const double* q = &ref.x[3 * j];
      const double d = std::hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]);
      sum += d * d;
      e.max = std::max(e.max, std::isfinite(d) ? d : std::numeric_limits<double>::infinity());
      ++e.matched;
      ++i;
      ++j;
    }
  }
  e.rms = e.matched ? std::sqrt(sum / static_cast<double>(e.matched)) : 0.0;
  return e;
}

struct Setting {
  std::string integrator;
  double dt = 0.0;         // requested step (dopri5: the scene's, its initial step)
  double tolerance = 0.0;  // dopri5 only
  bool adaptive = false;
};

struct SceneRun {
  Setting setting;
  double dtUsed = 0.0;  // fixed: the step taken (divides the frame interval); dopri5: mean
  double errRms = 0.0, errMax = 0.0, matched = 1.0;
  // The predictability horizon: the first frame time whose RMS error passes --tolerance
  // (unstable: when it blew up; -1: never within the run).
  double horizon = -1.0;
  double perSimSecond = 0.0;  // wall time of the stepping per simulated second (median)
  double perSimMin = 0.0, perSimMax = 0.0;  // the fastest and the slowest timed run
  double simulated = 0.0;
  long long evals = 0, cg = 0, steps = 0;
  int repeats = 1;
  std::string status = "ok";  // ok | unstable | failed
  std::string note;
  bool meets = false, recommended = false;
  bool stable() const { return status == "ok"; }
};

struct Study {
  SceneSpec spec;  // the scene as studied (duration set, [compare] dropped)
  std::vector<Setting> settings;
  double interval = 0.0;  // the frame interval, 1/fps
  int frames = 0;
  double tolerance = 0.0;  // --tolerance: the horizon's threshold too
  std::vector<std::string> notes;
};

// Steps per frame a requested dt gives (World::advanceTo).
long long stepsPerFrame(double interval, double dt) {
  return std::max<long long>(1, static_cast<long long>(std::ceil(interval / dt - 1e-9)));
}

// CPU time of this process (the run budget: unlike wall time, not stretched by other load).
double cpuSeconds() {
  timespec ts{};
  ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double stepOf(double interval, long long n) { return interval / static_cast<double>(n); }

// The scene as one setting runs it.
SceneSpec sceneFor(const Study& st, const Setting& set) {
  SceneSpec s = st.spec;
  s.integrator = set.integrator;
  s.dt = set.dt;
  if (set.adaptive) s.tolerance = set.tolerance;
  return s;
}

// Particle-frames compared with the reference, and the reference's.
struct MatchCount {
  long long matched = 0, total = 0;
};

// One frame's positions against the reference's: the run's worst RMS and largest distance;
// an UnstableError when they diverged (non-finite, or beyond kHuge).
void scoreFrame(const FrameState& now, const FrameState& ref, double t, double tolerance,
                SceneRun& r, MatchCount& count) {
  const FrameError e = compare(now, ref);
  if (!std::isfinite(e.rms) || !(e.max <= kHuge)) {
    std::ostringstream m;
    m << "positions diverged from the reference (" << e.max << " m) at t = " << t << " s";
    throw UnstableError(m.str());
  }
  r.errRms = std::max(r.errRms, e.rms);
  r.errMax = std::max(r.errMax, e.max);
  if (r.horizon < 0 && e.rms > tolerance) r.horizon = t;
  count.matched += e.matched;
  count.total += e.reference;
}

std::string overBudgetNote(const Study& st, const Setting& set, double seconds, double t) {
  std::ostringstream m;
  m << "stopped after " << studyNum(seconds) << " s of stepping at t = " << studyNum(t) << " s of "
    << studyNum(st.spec.duration) << " s; the costlier settings of " << set.integrator
    << " after it were not run";
  return m.str();
}

// What the run's World counted, and the per-run figures derived from it.
void finishRun(const World& w, double seconds, const MatchCount& count, SceneRun& r) {
  if (!r.stable()) r.errRms = r.errMax = std::numeric_limits<double>::infinity();
  if ((r.status == "unstable" || r.status == "failed") && r.horizon < 0) r.horizon = w.particles.t;
  r.matched =
      count.total > 0 ? static_cast<double>(count.matched) / static_cast<double>(count.total) : 1.0;
  r.perSimSecond = r.simulated > 0 ? seconds / r.simulated : 0.0;
  r.evals = w.integrator->derivEvals();
  r.cg = w.integrator->linearSolveIterations();
  r.steps = w.steps();
  if (r.setting.adaptive && r.steps > 0) r.dtUsed = r.simulated / static_cast<double>(r.steps);
}

// One run of the scene at one setting, frames 1 .. N-1: scored against `ref` and/or recorded
// into `record` when given. budget > 0: stop the run (status "too slow") once its stepping
// has taken that long. Ctrl-C throws Interrupted.
SceneRun runScene(const Study& st, const Setting& set, const Trajectory* ref, Trajectory* record,
                  double budget = 0.0) {
  SceneRun r;
  r.setting = set;
  std::unique_ptr<World> w = buildWorld(sceneFor(st, set));
  double seconds = 0.0;
  const double cpu0 = cpuSeconds();
  FrameState now;
  MatchCount count;
  try {
    for (int k = 1; k < st.frames; ++k) {
      if (interrupted()) throw Interrupted{};
      const Stopwatch sw;
      const double h = w->advanceTo(static_cast<double>(k) / st.spec.fps);
      seconds += sw.seconds();
      r.simulated = w->particles.t;
      if (!set.adaptive) r.dtUsed = h;
      w->checkStable();
      if (ref || record) snapshot(w->particles, now);
      if (ref)
        scoreFrame(now, (*ref)[static_cast<std::size_t>(k - 1)], w->particles.t, st.tolerance, r,
                   count);
      if (record) record->push_back(now);
      if (budget > 0 && k + 1 < st.frames && cpuSeconds() - cpu0 > budget) throw OverBudget{};
    }
  } catch (const OverBudget&) {
    r.status = "too slow";
    r.note = overBudgetNote(st, set, seconds, w->particles.t);
  } catch (const UnstableError& e) {
    r.status = "unstable";
    r.note = e.what();
  } catch (const Error& e) {  // dopri5's step underflow, a CG breakdown
    r.status = "failed";
    r.note = e.what();
  }
  finishRun(*w, seconds, count, r);
  return r;
}

// Error of one trajectory against another (both recorded), in the study's norm.
SceneRun compareTrajectories(const Trajectory& a, const Trajectory& ref) {
  SceneRun r;
  for (std::size_t k = 0; k < std::min(a.size(), ref.size()); ++k) {
    const FrameError e = compare(a[k], ref[k]);
    r.errRms = std::max(r.errRms, e.rms);
    r.errMax = std::max(r.errMax, e.max);
  }
  return r;
}

// ---- options ----------------------------------------------------------------------------

std::vector<std::string> splitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) {
    const auto a = item.find_first_not_of(" \t");
    const auto b = item.find_last_not_of(" \t");
    out.push_back(a == std::string::npos ? "" : item.substr(a, b - a + 1));
  }
  return out;
}

std::string allNames() {
  std::string s;
  for (const auto& n : integratorNames()) s += (s.empty() ? "" : " | ") + n;
  return s;
}

// The InputError validateOverrides gives for this integrator on this scene, "" if none.
std::string integratorProblem(const SceneSpec& spec, const std::string& name) {
  SceneSpec c = spec;
  c.integrator = name;
  try {
    validateOverrides(c);
  } catch (const InputError& e) {
    std::string m = e.what();
    const std::string prefix = "--integrator: ";
    return m.rfind(prefix, 0) == 0 ? m.substr(prefix.size()) : m;
  }
  return "";
}

// The shortest of %.6g … %.17g that reads back as v (for the lines to paste).
std::string exactNum(double v) {
  char b[40];
  for (int p = 6; p <= 17; ++p) {
    std::snprintf(b, sizeof b, "%.*g", p, v);
    if (std::strtod(b, nullptr) == v) break;
  }
  return b;
}

// v rounded to 12 significant digits (1e-6 · 100 is 9.999999999999999e-05, not 1e-4).
double tidy(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.12g", v);
  return std::strtod(b, nullptr);
}

// The integrators studied: --integrators (each known and applicable to the scene), else every
// one that applies (a note names those that do not).
std::vector<std::string> studiedIntegrators(const StudyOptions& o, Study& st) {
  std::vector<std::string> integrators;
  if (o.integratorsGiven) {
    for (const auto& n : splitList(o.integrators)) {
      const auto& names = integratorNames();
      if (std::find(names.begin(), names.end(), n) == names.end())
        throw InputError("--integrators: unknown integrator \"" + n + "\" (" + allNames() + ")");
      const std::string why = integratorProblem(st.spec, n);
      if (!why.empty()) throw InputError("--integrators: " + why);
      if (std::find(integrators.begin(), integrators.end(), n) == integrators.end())
        integrators.push_back(n);
    }
    if (integrators.empty()) throw InputError("--integrators: expected a comma list of names");
    return integrators;
  }
  std::vector<std::string> skipped;
  for (const auto& n : integratorNames())
    (integratorProblem(st.spec, n).empty() ? integrators : skipped).push_back(n);
  if (!skipped.empty()) {
    std::string list;
    for (const auto& n : skipped) list += (list.empty() ? "" : ", ") + n;
    st.notes.push_back("Not studied: " + list +
                       " (a velocity-field scene is a first-order system; those methods need "
                       "the x/v split).");
  }
  return integrators;
}

// The simulated duration: --duration, else the scene's capped at kDefaultDuration
// (kQuickDuration with --quick); at least one frame, at most SceneLimits::kMaxFrames.
void setDuration(const StudyOptions& o, Study& st) {
  SceneSpec& spec = st.spec;
  if (o.durationGiven) {
    if (!(o.duration > 0.0 && o.duration <= 1e6 && std::isfinite(o.duration)))
      throw InputError("--duration: expected a duration in seconds, > 0");
    spec.duration = o.duration;
  } else {
    const double cap = o.quick ? kQuickDuration : kDefaultDuration;
    if (spec.duration > cap) {
      std::ostringstream m;
      m << "Studied the first " << studyNum(cap) << " s of the scene's " << studyNum(spec.duration)
        << " s (the default: min(scene duration, " << studyNum(cap)
        << " s); --duration S studies more).";
      st.notes.push_back(m.str());
      spec.duration = cap;
    }
  }
  if (std::lround(spec.duration * spec.fps) < 1)
    throw InputError("--duration: shorter than one frame (1/fps = " + studyNum(1.0 / spec.fps) +
                     " s)");
  if (frameCountFor(spec.duration, spec.fps) > SceneLimits::kMaxFrames)
    throw InputError("--duration: more than " + std::to_string(SceneLimits::kMaxFrames) +
                     " frames");
  st.frames = spec.frameCount();
  st.interval = 1.0 / spec.fps;
}

// --dts (each in (0, 10] s), else the scene's dt times 4 .. 1/8 (2 .. 1/2 with --quick).
std::vector<double> requestedSteps(const StudyOptions& o, const SceneSpec& spec) {
  std::vector<double> dts;
  if (o.dtsGiven) {
    for (const auto& item : splitList(o.dts)) {
      char* end = nullptr;
      const double v = std::strtod(item.c_str(), &end);
      if (item.empty() || *end != '\0' || !(v > 0.0 && v <= 10.0 && std::isfinite(v)))
        throw InputError(
            "--dts: expected a comma list of time steps in seconds, each > 0 and "
            "<= 10, got \"" +
            item + "\"");
      dts.push_back(v);
    }
  } else {
    const std::vector<double> factors =
        o.quick ? std::vector<double>{2, 1, 0.5} : std::vector<double>{4, 2, 1, 0.5, 0.25, 0.125};
    for (double f : factors) dts.push_back(spec.dt * f);
  }
  std::sort(dts.begin(), dts.end(), std::greater<>());
  return dts;
}

// The steps run, largest first: requested steps that give the same step per frame are one
// run (the smallest requested is kept: the closest to the step taken), with a note.
std::vector<double> sweptSteps(const StudyOptions& o, Study& st) {
  std::vector<double> unique;
  for (double dt : requestedSteps(o, st.spec)) {
    if (!unique.empty() &&
        stepsPerFrame(st.interval, unique.back()) == stepsPerFrame(st.interval, dt)) {
      std::ostringstream m;
      m << "dt = " << studyNum(unique.back()) << " s and " << studyNum(dt)
        << " s give the same step ("
        << studyNum(stepOf(st.interval, stepsPerFrame(st.interval, dt)))
        << " s, a whole number of steps per frame): run once, as dt = " << studyNum(dt) << ".";
      st.notes.push_back(m.str());
      unique.back() = dt;
      continue;
    }
    unique.push_back(dt);
  }
  return unique;
}

// One setting per integrator and step; dopri5: a sweep of tolerances around the scene's.
void addSettings(const StudyOptions& o, const std::vector<std::string>& integrators,
                 const std::vector<double>& steps, Study& st) {
  const std::vector<double> tolFactors = o.quick
                                             ? std::vector<double>{10, 1, 0.1}
                                             : std::vector<double>{1e2, 1e1, 1, 1e-1, 1e-2, 1e-3};
  const SceneSpec& spec = st.spec;
  for (const auto& n : integrators) {
    if (makeIntegrator(n)->adaptive()) {
      for (double f : tolFactors)
        st.settings.push_back({n, spec.dt, tidy(std::clamp(spec.tolerance * f, 1e-13, 0.1)), true});
    } else {
      for (double dt : steps) st.settings.push_back({n, dt, 0.0, false});
    }
  }
}

// What the study cannot show about this scene: [compare] lanes (dropped: the base scene is
// studied), emitters and colliders (both limit the order of every method).
void addSceneNotes(Study& st) {
  SceneSpec& spec = st.spec;
  if (!spec.compareIntegrators.empty()) {
    st.notes.push_back("The scene's [compare] lanes are not studied: the base scene (integrator " +
                       spec.integrator + ") is.");
    spec.compareIntegrators.clear();
  }
  if (!spec.emitters.empty())
    st.notes.push_back(
        "Emitters: ids do not depend on dt (the k-th particle emitted always gets the same id "
        "and the same random draws), but birth and death times do: a particle is born inside "
        "the step in which it falls due (births are spread evenly over that step) and dies at "
        "the end of the step in which its age passes its lifetime. So emitted particles carry an "
        "O(dt) position error for every integrator, and at each frame only the particles alive "
        "in both runs are compared (column matched: the fraction of the reference's "
        "particle-frames compared).");
  if (!spec.colliders.empty())
    st.notes.push_back(
        "Colliders: contacts are resolved after each step, which is first order in dt whatever "
        "the integrator, so every method's error falls at most linearly once contacts matter.");
}

// The scene and the settings to run, every option checked (InputError naming it).
Study prepare(const StudyOptions& o, std::vector<std::string>& integrators) {
  Study st;
  st.spec = loadScene(o.scene, Overrides{});
  integrators = studiedIntegrators(o, st);
  if (!(o.tolerance > 0.0 && std::isfinite(o.tolerance)))
    throw InputError("--tolerance: expected an RMS position error in metres, > 0");
  st.tolerance = o.tolerance;
  setDuration(o, st);
  addSettings(o, integrators, sweptSteps(o, st), st);
  addSceneNotes(st);
  return st;
}

// ---- output -----------------------------------------------------------------------------

std::string settingText(const SceneRun& r) {
  std::ostringstream s;
  if (r.setting.adaptive)
    s << "tolerance = " << studyNum(r.setting.tolerance);
  else
    s << "dt = " << studyNum(r.setting.dt);
  return s.str();
}

std::string csvText(const std::vector<SceneRun>& runs) {
  std::ostringstream s;
  s << "integrator,dt,dt_used,tolerance,error_rms,error_max,matched,seconds_per_sim_second,"
       "runs,deriv_evals,cg_iterations,steps,stable,status,meets_tolerance,recommended,horizon,"
       "seconds_per_sim_second_median,seconds_per_sim_second_min,seconds_per_sim_second_max\n";
  for (const auto& r : runs)
    s << r.setting.integrator << ',' << (r.setting.adaptive ? "" : exactNum(r.setting.dt)) << ','
      << studyNum(r.dtUsed) << ','
      << (r.setting.adaptive ? exactNum(r.setting.tolerance) : std::string()) << ','
      << studyNum(r.errRms) << ',' << studyNum(r.errMax) << ',' << studyNum(r.matched) << ','
      << studyNum(r.perSimSecond) << ',' << r.repeats << ',' << r.evals << ',' << r.cg << ','
      << r.steps << ',' << (r.stable() ? 1 : 0) << ',' << r.status << ',' << (r.meets ? 1 : 0)
      << ',' << (r.recommended ? 1 : 0) << ',' << (r.horizon >= 0 ? studyNum(r.horizon) : "") << ','
      << studyNum(r.perSimSecond) << ',' << studyNum(r.perSimMin) << ',' << studyNum(r.perSimMax)
      << '\n';
  return s.str();
}

struct Reference {
  std::string method;
  double dt = 0.0, checkDt = 0.0;
  double checkRms = 0.0, checkMax = 0.0;
  double seconds = 0.0;  // wall time of the reference and its check
  std::string how;       // how it was chosen, when not the first choice
};

std::string pasteLines(const Study& st, const SceneRun& r) {
  std::ostringstream s;
  s << "[solver]\nintegrator = \"" << r.setting.integrator << "\"\n";
  if (r.setting.adaptive)
    s << "dt = " << exactNum(st.spec.dt) << "                # dopri5: the initial step\n"
      << "tolerance = " << exactNum(r.setting.tolerance) << "\n";
  else
    s << "dt = " << exactNum(r.setting.dt) << "\n";
  return s.str();
}

std::string refText(const Reference& ref) {
  std::ostringstream s;
  s << ref.method << " at dt = " << studyNum(ref.dt) << " s";
  return s.str();
}

// study.md, the introduction: what was run, the error and cost measures, the reference.
void mdIntro(std::ostream& s, const Study& st, const Reference& ref, double tolerance, bool quick) {
  s << "# partsim study: " << st.spec.name << (quick ? " (--quick)" : "") << "\n\n"
    << "Scene `" << st.spec.path << "`, simulated for " << studyNum(st.spec.duration) << " s ("
    << st.frames << " frames at " << st.spec.fps << " fps), no rendering.\n\n"
    << "**Error**: at each output frame, the RMS over the moving particles present in both runs "
       "(matched by id) of the distance |x − x_ref|; `error_rms` is the worst frame's RMS (what "
       "the tolerance, "
    << studyNum(tolerance)
    << " m, bounds), `error_max` the largest single distance. **Cost**: wall time of the stepping "
       "per simulated second (a run whose stepping takes under "
    << studyNum(kRepeatBelow) << " s is repeated up to " << kMaxRepeats << " runs in all for about "
    << studyNum(kRepeatTotal) << " s; every stable run is timed at least " << kMinTimedRuns
    << " times; the median kept, the CSV adds the min and max; column runs), derivative "
       "evaluations, "
       "CG iterations (implicit-euler).\n\n"
    << "A run that takes more than " << studyNum(kRunBudget)
    << " s of CPU is stopped (**too slow**), and the costlier settings of its integrator after it "
       "are "
       "**skipped**.\n\n"
    << "**Reference**: " << refText(ref) << ". " << ref.how << "Its own error, estimated by "
    << ref.method << " at " << studyNum(ref.checkDt) << " s: RMS " << studyNum(ref.checkRms)
    << " m, max " << studyNum(ref.checkMax)
    << " m (an upper estimate: for a method of order p the finer run's error is about that / "
       "(2^p − 1)).\n";
}

// study.md, the table: one row per run. "too slow": stopped after kRunBudget s; "skipped": a
// cheaper setting was too slow.
void mdTable(std::ostream& s, const std::vector<SceneRun>& runs) {
  s << "\n| integrator | dt (s) | step used (s) | tolerance | error_rms (m) | error_max (m) | "
       "matched | s per sim s | runs | deriv evals | CG iterations | stable | meets tolerance "
       "|\n"
    << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : runs) {
    s << "| " << r.setting.integrator << (r.recommended ? " **(recommended)**" : "") << " | "
      << (r.setting.adaptive ? "-" : studyNum(r.setting.dt)) << " | " << studyNum(r.dtUsed)
      << (r.setting.adaptive ? " (mean)" : "") << " | "
      << (r.setting.adaptive ? studyNum(r.setting.tolerance) : "-") << " | "
      << (r.stable() ? studyNum(r.errRms) : "-") << " | " << (r.stable() ? studyNum(r.errMax) : "-")
      << " | " << studyNum(r.matched) << " | " << studyNum(r.perSimSecond) << " | " << r.repeats
      << " | " << r.evals << " | " << r.cg << " | " << (r.stable() ? "yes" : "**" + r.status + "**")
      << " | " << (r.meets ? "yes" : "no") << " |\n";
  }
  bool anyNote = false;
  for (const auto& r : runs)
    if (!r.note.empty()) {
      if (!anyNote) s << "\nWhy runs were marked unstable, failed or too slow:\n\n";
      anyNote = true;
      s << "- " << r.setting.integrator << ", " << settingText(r) << ": " << r.note << "\n";
    }
}

// study.md, the recommendation, with the [solver] lines to paste.
void mdRecommendation(std::ostream& s, const Study& st, const SceneRun* best, double tolerance) {
  s << "\n## Recommendation\n\n";
  if (best) {
    s << "The cheapest stable setting whose error_rms meets " << studyNum(tolerance) << " m: **"
      << best->setting.integrator << "**, " << settingText(*best) << " (error_rms "
      << studyNum(best->errRms) << " m, " << studyNum(best->perSimSecond)
      << " s per simulated second). Paste into the scene:\n\n```toml\n"
      << pasteLines(st, *best) << "```\n";
  } else {
    s << "No stable run met " << studyNum(tolerance)
      << " m: use smaller steps (--dts), or a looser --tolerance.\n";
  }
}

std::string mdText(const Study& st, const std::vector<SceneRun>& runs, const Reference& ref,
                   const SceneRun* best, double tolerance, bool quick) {
  std::ostringstream s;
  mdIntro(s, st, ref, tolerance, quick);
  for (const auto& n : st.notes) s << "\n" << n << "\n";
  mdTable(s, runs);
  mdRecommendation(s, st, best, tolerance);
  return s.str();
}

std::string referenceCsv(const Reference& ref) {
  std::ostringstream s;
  s << "reference,dt,check_dt,check_error_rms,check_error_max\n"
    << ref.method << ',' << exactNum(ref.dt) << ',' << exactNum(ref.checkDt) << ','
    << studyNum(ref.checkRms) << ',' << studyNum(ref.checkMax) << '\n';
  return s.str();
}

// A run as a point of the plot: its costs per simulated second, labelled with its dt
// (dopri5: its tolerance).
WorkPrecisionPoint plotPoint(const SceneRun& r) {
  return workPrecisionPoint({r.perSimSecond, r.perSimMin, r.perSimMax}, r.evals, r.simulated,
                            r.errRms, r.stable(),
                            pointLabel(r.setting.adaptive, r.setting.dt, r.setting.tolerance));
}

bool drawPlot(const Study& st, const std::vector<SceneRun>& runs, const SceneRun* best,
              double tolerance, const fs::path& png) {
  WorkPrecisionPlot plot;
  plot.title = "work-precision: " + st.spec.name + " (" + studyNum(st.spec.duration) + " s)";
  plot.ylabel = "worst frame's RMS over the particles of |x − x_ref| (m)";
  plot.timeLabel = "wall time per simulated second (s): median of ≥ " +
                   std::to_string(kMinTimedRuns) + " runs, bars min–max";
  for (const auto& r : runs) {
    if (plot.series.empty() || plot.series.back().name != r.setting.integrator)
      plot.series.push_back({r.setting.integrator, {}});
    if (r.stable() || r.status == "unstable" || r.status == "failed")
      plot.series.back().points.push_back(plotPoint(r));
  }
  plot.tolerance = tolerance;
  plot.toleranceLabel = "tolerance " + studyNum(tolerance) + " m";
  if (best) {
    plot.highlight = true;
    plot.highlighted = plotPoint(*best);
    plot.highlightLabel = "recommended: " + best->setting.integrator + ", " + settingText(*best);
  }
  return drawWorkPrecisionPlot(plot, png);
}

// The output folder: created before the runs (so an unwritable one fails at once) and
// removed again if the study fails while it is still empty and was made by us.
class OutputDir {
 public:
  explicit OutputDir(fs::path dir) : dir_(std::move(dir)) {
    std::error_code ec;
    const bool existed = fs::exists(dir_, ec);
    fs::create_directories(dir_, ec);
    if (ec || !fs::is_directory(dir_) || ::access(dir_.c_str(), W_OK) != 0)
      throw InputError("-o: cannot create or write the output folder " + dir_.string() +
                       (ec ? ": " + ec.message() : ""));
    created_ = !existed;
  }
  ~OutputDir() {
    if (!created_ || done_) return;
    std::error_code ec;
    if (fs::is_empty(dir_, ec)) fs::remove(dir_, ec);
  }
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;
  const fs::path& path() const { return dir_; }
  void done() { done_ = true; }

 private:
  fs::path dir_;
  bool created_ = false, done_ = false;
};

class Progress {
 public:
  Progress(bool enabled, std::string name, int total)
      : enabled_(enabled), name_(std::move(name)), total_(total) {}
  void show(const std::string& what) {
    if (!enabled_) return;
    std::fprintf(stderr, "\r\033[Kstudy %s: %d/%d %s (%.0f s)", name_.c_str(), ++done_, total_,
                 what.c_str(), clock_.seconds());
    std::fflush(stderr);
  }
  void finish() {
    if (enabled_) std::fprintf(stderr, "\r\033[K");
  }

 private:
  bool enabled_;
  std::string name_;
  int total_, done_ = 0;
  Stopwatch clock_;
};

// ---- the reference ------------------------------------------------------------------------

// The reference run and its recorded trajectory (what every sweep run is scored against).
struct ReferenceRun {
  Reference ref;
  Trajectory traj;
};

// The first stable of: rk4 at kReferenceFactor times finer than the smallest step studied,
// rk4 4x finer still, the scene's own integrator (UnstableError when none is).
void chooseReference(const Study& st, Progress& progress, ReferenceRun& r) {
  long long nMin = 1;
  for (const auto& s : st.settings)
    nMin = std::max(nMin, stepsPerFrame(st.interval, s.adaptive ? st.spec.dt : s.dt));
  const long long nRef = kReferenceFactor * nMin;
  std::vector<std::pair<std::string, long long>> tries = {{"rk4", nRef}, {"rk4", 4 * nRef}};
  if (st.spec.integrator != "rk4") tries.push_back({st.spec.integrator, nRef});
  std::string why;
  for (const auto& [method, n] : tries) {
    progress.show("reference: " + method + " at dt = " + studyNum(stepOf(st.interval, n)));
    r.traj.clear();
    const SceneRun run =
        runScene(st, {method, stepOf(st.interval, n), 0.0, false}, nullptr, &r.traj);
    if (run.stable()) {
      r.ref.method = method;
      r.ref.dt = stepOf(st.interval, n);
      break;
    }
    why += method + " at dt = " + studyNum(stepOf(st.interval, n)) + " s was " + run.status + " (" +
           run.note + "). ";
  }
  if (r.ref.method.empty())
    throw UnstableError("study: no stable reference run: " + why +
                        "The scene is too stiff for the steps studied; try smaller --dts.");
  if (!why.empty())
    r.ref.how = why + "So the reference is " + refText(r.ref) + ". ";
  else
    r.ref.how =
        "(" + std::to_string(kReferenceFactor) + " times finer than the smallest step studied.) ";
}

// How the refinement came about, for ref.how.
std::string refinedText(const std::string& method, bool checked, double coarse, double now) {
  std::ostringstream m;
  if (!checked)
    m << method << " at twice the step was unstable, so the reference was refined once "
      << "more. ";
  else
    m << method << " at twice the step differed from it by " << studyNum(coarse)
      << " m RMS, so the reference was refined once more (that difference is now " << studyNum(now)
      << " m"
      << (now > 0.5 * coarse
              ? ": it hardly shrinks with the step, so over this duration the scene is "
                "sensitive to small changes (contacts, chaos) and errors below it are "
                "not resolved; a shorter --duration studies the part before that"
              : "")
      << "). ";
  return m.str();
}

// The reference at half its step (n steps per frame now): the finer run becomes the reference
// and the first one its check.
void refineReference(const Study& st, long long n, bool checked, Progress& progress,
                     ReferenceRun& r) {
  Reference& ref = r.ref;
  const double coarse = ref.checkRms;
  progress.show("reference refined: " + ref.method + " at dt = " + studyNum(ref.dt / 2));
  Trajectory finer;
  const SceneRun run =
      runScene(st, {ref.method, stepOf(st.interval, 2 * n), 0.0, false}, nullptr, &finer);
  if (!run.stable())
    throw UnstableError("study: the reference " + ref.method +
                        " became unstable at a smaller step: " + run.note);
  const SceneRun c = compareTrajectories(r.traj, finer);
  ref.checkDt = ref.dt;
  ref.dt /= 2;
  ref.checkRms = c.errRms;
  ref.checkMax = c.errMax;
  ref.how += refinedText(ref.method, checked, coarse, c.errRms);
  r.traj = std::move(finer);
}

// The reference's own error: the same method at twice its step. That check unstable, or not
// far below the tolerance: the reference is refined once.
void checkReference(const Study& st, double tolerance, Progress& progress, ReferenceRun& r) {
  Reference& ref = r.ref;
  const long long n = std::llround(st.interval / ref.dt);
  progress.show("reference check: " + ref.method + " at dt = " + studyNum(2 * ref.dt));
  SceneRun check;
  check.status = "unstable";
  if (n % 2 == 0)
    check = runScene(st, {ref.method, stepOf(st.interval, n / 2), 0.0, false}, &r.traj, nullptr);
  const bool checked = check.stable();
  if (checked) {
    ref.checkDt = 2 * ref.dt;
    ref.checkRms = check.errRms;
    ref.checkMax = check.errMax;
  }
  if (!checked || check.errRms > 0.1 * tolerance) refineReference(st, n, checked, progress, r);
}

ReferenceRun makeReference(const Study& st, double tolerance, Progress& progress) {
  const Stopwatch clock;
  ReferenceRun r;
  chooseReference(st, progress, r);
  checkReference(st, tolerance, progress, r);
  r.ref.seconds = clock.seconds();
  return r;
}

// ---- the sweep ----------------------------------------------------------------------------

SceneRun skippedRun(const Setting& set) {
  SceneRun skipped;
  skipped.setting = set;
  skipped.status = "skipped";
  skipped.errRms = skipped.errMax = std::numeric_limits<double>::infinity();
  skipped.repeats = 0;
  return skipped;
}

// A stable run is timed kMinTimedRuns times in all (timing_stats.h); a cheap one (under
// kRepeatBelow s of stepping) more, to about kRepeatTotal s of stepping (at most kMaxRepeats
// runs): a few-millisecond run's time varies with other load (docs/notes-app.md). The
// median, min and max are kept.
void retime(const Study& st, const Setting& set, SceneRun& r) {
  const double first = r.perSimSecond * r.simulated;  // s of stepping
  const int count =
      first >= kRepeatBelow
          ? kMinTimedRuns
          : static_cast<int>(std::clamp(std::ceil(kRepeatTotal / std::max(first, 1e-6)),
                                        static_cast<double>(kMinTimedRuns),
                                        static_cast<double>(kMaxRepeats)));
  bool firstTaken = false;
  const TimingStats t = timeRepeated(count, [&] {
    if (!firstTaken) {
      firstTaken = true;
      return r.perSimSecond;
    }
    return runScene(st, set, nullptr, nullptr).perSimSecond;
  });
  r.perSimSecond = t.median;
  r.perSimMin = t.min;
  r.perSimMax = t.max;
  r.repeats = t.runs;
}

// Every setting, scored against the reference; after a run over kRunBudget, the costlier
// settings of its integrator are skipped.
std::vector<SceneRun> sweep(const Study& st, const StudyOptions& o, const Trajectory& refTraj,
                            Progress& progress) {
  std::vector<SceneRun> runs;
  std::vector<std::string> overBudget;  // integrators whose last run was stopped
  for (const auto& set : st.settings) {
    if (std::find(overBudget.begin(), overBudget.end(), set.integrator) != overBudget.end()) {
      runs.push_back(skippedRun(set));
      progress.show(set.integrator + " skipped");
      continue;
    }
    progress.show(set.integrator + (set.adaptive ? " tolerance = " + studyNum(set.tolerance)
                                                 : " dt = " + studyNum(set.dt)));
    SceneRun r = runScene(st, set, &refTraj, nullptr, kRunBudget);
    if (r.status == "too slow") overBudget.push_back(set.integrator);
    r.perSimMin = r.perSimMax = r.perSimSecond;
    if (r.stable()) retime(st, set, r);
    r.meets = r.stable() && r.errRms <= o.tolerance;
    runs.push_back(std::move(r));
  }
  return runs;
}

// The cheapest run that meets the tolerance, marked recommended; nullptr if none does.
SceneRun* recommend(std::vector<SceneRun>& runs) {
  SceneRun* best = nullptr;
  for (auto& r : runs)
    if (r.meets && (!best || r.perSimSecond < best->perSimSecond)) best = &r;
  if (best) best->recommended = true;
  return best;
}

// ---- output and summary -------------------------------------------------------------------

struct StudyFiles {
  fs::path dir, png;
  bool haveGnuplot = false, plotted = false;
};

StudyFiles writeFiles(const Study& st, const std::vector<SceneRun>& runs, const Reference& ref,
                      const SceneRun* best, const StudyOptions& o, const fs::path& dir) {
  StudyFiles f;
  f.dir = dir;
  writeStudyText(dir / "study.csv", csvText(runs));
  writeStudyText(dir / "study.md", mdText(st, runs, ref, best, o.tolerance, o.quick));
  writeStudyText(dir / "reference.csv", referenceCsv(ref));
  f.haveGnuplot = findGnuplot();
  f.png = dir / (st.spec.name + ".png");
  f.plotted = f.haveGnuplot && drawPlot(st, runs, best, o.tolerance, f.png);
  return f;
}

void printHeadline(const Study& st, const std::vector<SceneRun>& runs, const Reference& ref,
                   double tolerance) {
  int unstable = 0;
  for (const auto& r : runs) unstable += r.status == "unstable" || r.status == "failed";
  std::printf("study of %s: %zu runs (%d unstable or failed), %s s simulated each (%d frames)\n",
              st.spec.path.c_str(), runs.size(), unstable, studyNum(st.spec.duration).c_str(),
              st.frames);
  for (const auto& n : st.notes)
    if (n.rfind("Studied the first", 0) == 0 || n.rfind("The scene's [compare]", 0) == 0 ||
        n.rfind("Not studied", 0) == 0)
      std::printf("  note: %s\n", n.c_str());
  std::printf("  reference: %s; its own error, estimated by %s at %s s: RMS %s m, max %s m\n",
              refText(ref).c_str(), ref.method.c_str(), studyNum(ref.checkDt).c_str(),
              studyNum(ref.checkRms).c_str(), studyNum(ref.checkMax).c_str());
  if (ref.checkRms > 0.1 * tolerance)
    std::printf(
        "  warning: the reference's estimated error is not far below the tolerance, so "
        "errors near it are uncertain\n");
}

// One integrator's runs: the cheapest that meets the tolerance, the most accurate stable one,
// and how many were unstable/failed and too slow/skipped.
struct IntegratorTally {
  const SceneRun* cheapest = nullptr;
  const SceneRun* accurate = nullptr;
  const SceneRun* longest = nullptr;  // the run with the longest horizon (never passed: longest)
  int bad = 0, slow = 0, count = 0;
};

IntegratorTally tally(const std::vector<SceneRun>& runs, const std::string& name) {
  IntegratorTally t;
  for (const auto& r : runs) {
    if (r.setting.integrator != name) continue;
    ++t.count;
    if (r.status == "unstable" || r.status == "failed") ++t.bad;
    if (r.status == "too slow" || r.status == "skipped") ++t.slow;
    if (r.meets && (!t.cheapest || r.perSimSecond < t.cheapest->perSimSecond)) t.cheapest = &r;
    if (r.stable() && (!t.accurate || r.errRms < t.accurate->errRms)) t.accurate = &r;
    const auto longer = [](const SceneRun& a, const SceneRun* b) {  // -1 (never) is longest
      return !b || (b->horizon >= 0 && (a.horizon < 0 || a.horizon > b->horizon));
    };
    if (r.status != "too slow" && r.status != "skipped" && longer(r, t.longest)) t.longest = &r;
  }
  return t;
}

void printIntegratorLine(const std::vector<SceneRun>& runs, const std::string& name,
                         double tolerance) {
  const IntegratorTally t = tally(runs, name);
  std::printf("  %-17s", name.c_str());
  if (t.cheapest)
    std::printf("cheapest within %s m: %s (error %s m, %s s per sim s)",
                studyNum(tolerance).c_str(), settingText(*t.cheapest).c_str(),
                studyNum(t.cheapest->errRms).c_str(), studyNum(t.cheapest->perSimSecond).c_str());
  else if (t.accurate)
    std::printf("never meets %s m; best %s m at %s", studyNum(tolerance).c_str(),
                studyNum(t.accurate->errRms).c_str(), settingText(*t.accurate).c_str());
  else if (t.bad == t.count)
    std::printf("unstable at every setting studied");
  else
    std::printf("no run completed");
  if (t.bad > 0 && t.bad < t.count) std::printf(" (%d of %d runs unstable)", t.bad, t.count);
  if (t.slow > 0)
    std::printf(" (%d of %d runs too slow or skipped: over %s s)", t.slow, t.count,
                studyNum(kRunBudget).c_str());
  if (t.longest && t.longest->horizon >= 0)
    std::printf("; horizon %s s at best (%s)", studyNum(t.longest->horizon).c_str(),
                settingText(*t.longest).c_str());
  else if (t.longest)
    std::printf("; within %s m over the whole run at %s", studyNum(tolerance).c_str(),
                settingText(*t.longest).c_str());
  std::printf("\n");
}

void printRecommendation(const Study& st, const SceneRun* best, double tolerance) {
  if (!best) {
    std::printf(
        "recommended: none: no stable run met %s m (try smaller --dts or a looser "
        "--tolerance)\n",
        studyNum(tolerance).c_str());
    return;
  }
  std::printf("recommended (cheapest stable run with error <= %s m): %s, %s\n",
              studyNum(tolerance).c_str(), best->setting.integrator.c_str(),
              settingText(*best).c_str());
  std::printf("paste into %s:\n", st.spec.path.c_str());
  std::istringstream lines(pasteLines(st, *best));
  for (std::string line; std::getline(lines, line);) std::printf("  %s\n", line.c_str());
}

void printFiles(const StudyFiles& f) {
  std::printf("  %s, %s, %s\n", (f.dir / "study.csv").string().c_str(),
              (f.dir / "study.md").string().c_str(), (f.dir / "reference.csv").string().c_str());
  if (f.plotted)
    std::printf("  work-precision plot: %s\n", f.png.string().c_str());
  else if (!f.haveGnuplot)
    std::printf(
        "  note: gnuplot is not installed, so the plot was skipped "
        "(apt-get install gnuplot-nox)\n");
}

void printSummary(const Study& st, const std::vector<SceneRun>& runs, const Reference& ref,
                  const SceneRun* best, const std::vector<std::string>& integrators,
                  double tolerance, const StudyFiles& files) {
  printHeadline(st, runs, ref, tolerance);
  std::printf("  error: worst frame's RMS position error over matched particles (m)\n");
  for (const auto& name : integrators) printIntegratorLine(runs, name, tolerance);
  printRecommendation(st, best, tolerance);
  printFiles(files);
}

}  // namespace

// Stages: prepare (every option checked) -> output folder -> reference (chosen, checked,
// refined) -> sweep -> recommendation -> files -> summary. Ctrl-C stops it with nothing
// written (an output folder it created is removed).
int cmdSceneStudy(const StudyOptions& o) {
  const Stopwatch total;
  installInterruptHandlers();
  std::vector<std::string> integrators;
  const Study st = prepare(o, integrators);
  OutputDir out(o.outDir.empty() ? fs::path("output") / (st.spec.name + "-study")
                                 : fs::path(o.outDir));
  Progress progress(!o.quiet && ::isatty(2), st.spec.name,
                    static_cast<int>(st.settings.size()) + 2);
  try {
    const ReferenceRun reference = makeReference(st, o.tolerance, progress);
    const Stopwatch sweepClock;
    std::vector<SceneRun> runs = sweep(st, o, reference.traj, progress);
    const double sweepSeconds = sweepClock.seconds();
    progress.finish();
    const SceneRun* best = recommend(runs);

    const Stopwatch writeClock;
    const StudyFiles files = writeFiles(st, runs, reference.ref, best, o, out.path());
    out.done();
    printSummary(st, runs, reference.ref, best, integrators, o.tolerance, files);
    std::printf("time: reference %.1f s, sweep %.1f s, output %.1f s, total %.1f s\n",
                reference.ref.seconds, sweepSeconds, writeClock.seconds(), total.seconds());
  } catch (const Interrupted&) {
    progress.finish();
    std::fprintf(stderr, "partsim: study interrupted; nothing written\n");
    return 128 + interruptSignal();
  }
  return kExitOk;
}

}  // namespace partsim
