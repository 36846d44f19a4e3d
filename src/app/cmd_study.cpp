// cmd_study.cpp — `partsim study [-o DIR] [--quick] [--quiet]`: runs the study (study.cpp)
// and writes DIR/study.csv, DIR/study.md, DIR/reference.csv (how each reference was
// obtained and checked) and, when gnuplot is installed, one work-precision plot per problem
// (DIR/<problem>.png: error against wall time and against derivative evaluations, log-log,
// study_plot.h). Every file is written to a temporary name and renamed.
// With a SCENE it hands over to the scene study (scene_study.cpp).
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <sstream>
#include <string>

#include "app/scene_study.h"
#include "app/study.h"
#include "app/study_plot.h"
#include "app/timing_stats.h"
#include "core/error.h"
#include "core/stopwatch.h"
#include "io/atomic_file.h"
#include "solvers/integrator.h"

namespace partsim {

namespace {

namespace fs = std::filesystem;

std::string num(double v) { return studyNum(v); }

std::string csvText(const std::vector<StudyRow>& rows) {
  std::ostringstream s;
  s << "problem,integrator,dt,tolerance,error,seconds_per_sim_second,deriv_evals,cg_iterations,"
       "stable,seconds_per_sim_second_median,seconds_per_sim_second_min,"
       "seconds_per_sim_second_max,timed_runs\n";
  for (const auto& r : rows)
    s << r.problem << ',' << r.integrator << ',' << (r.dt > 0 ? num(r.dt) : "") << ','
      << (r.tolerance > 0 ? num(r.tolerance) : "") << ',' << num(r.error) << ','
      << num(r.secondsPerSimSecond) << ',' << r.derivEvals << ',' << r.cgIterations << ','
      << (r.stable ? 1 : 0) << ',' << num(r.secondsPerSimSecond) << ',' << num(r.secondsMin) << ','
      << num(r.secondsMax) << ',' << r.timedRuns << '\n';
  return s.str();
}

std::vector<StudyRow> sortedFor(const std::vector<StudyRow>& rows, const std::string& problem) {
  std::vector<StudyRow> out;
  for (const auto& r : rows)
    if (r.problem == problem) out.push_back(r);
  std::stable_sort(out.begin(), out.end(), [](const StudyRow& a, const StudyRow& b) {
    if (a.integrator != b.integrator) return a.integrator < b.integrator;
    if (a.dt != b.dt) return a.dt < b.dt;
    return a.tolerance < b.tolerance;
  });
  return out;
}

// study.md, a fine-step problem's reference and how far its check run is from it.
void mdReference(std::ostream& s, const StudyReference& ref, const std::vector<StudyRow>& pr) {
  double smallest = std::numeric_limits<double>::infinity();
  for (const auto& r : pr)
    if (r.stable && r.error > 0) smallest = std::min(smallest, r.error);
  s << "\nReference: " << ref.method << " at h = " << num(ref.dt) << " s. Check: " << ref.method
    << " at " << num(ref.checkDt) << " s differs from it by " << num(ref.checkDifference)
    << " (same error measure), against a smallest reported error "
    << "of " << num(smallest)
    << ": the reference's own error is at most that difference (about 1/15 of it at "
       "4th order).\n";
}

// study.md, a problem's table: one row per run; the max node error and energy drift columns
// only where some run measured them.
void mdTable(std::ostream& s, const std::vector<StudyRow>& pr) {
  const bool drift = std::any_of(pr.begin(), pr.end(), [](auto& r) { return r.energyDrift >= 0; });
  const bool maxCol = std::any_of(pr.begin(), pr.end(), [](auto& r) { return r.maxError >= 0; });
  s << "\n| integrator | dt (s) | tolerance | error | s per sim s (min–max) | deriv evals | CG "
       "iterations "
       "| stable |"
    << (maxCol ? " max node error |" : "") << (drift ? " energy drift |" : "") << "\n";
  s << "|---|---|---|---|---|---|---|---|" << (maxCol ? "---|" : "") << (drift ? "---|" : "")
    << "\n";
  for (const auto& r : pr) {
    s << "| " << r.integrator << " | " << (r.dt > 0 ? num(r.dt) : "-") << " | "
      << (r.tolerance > 0 ? num(r.tolerance) : "-") << " | " << (r.stable ? num(r.error) : "-")
      << " | " << num(r.secondsPerSimSecond) << " (" << num(r.secondsMin) << "–"
      << num(r.secondsMax) << ") | " << r.derivEvals << " | " << r.cgIterations << " | "
      << (r.stable ? "yes" : "**no**") << " |";
    if (maxCol) s << ' ' << (r.maxError >= 0 ? num(r.maxError) : "-") << " |";
    if (drift) s << ' ' << (r.energyDrift >= 0 ? num(r.energyDrift) : "-") << " |";
    s << "\n";
  }
}

std::string mdText(const StudyResult& result, bool quick) {
  std::ostringstream s;
  s << "# partsim study" << (quick ? " (--quick)" : "") << "\n\n"
    << "Every integrator on reference problems with known answers. error: the largest error "
       "over the run; time: wall time of the stepping per simulated second ("
    << "median of " << kMinTimedRuns << " runs; the CSV also gives the min and max"
    << "); unstable: the run blew up (checkStable, or a non-finite/huge error).\n";
  const auto& problems = studyProblems();
  for (std::size_t i = 0; i < problems.size(); ++i) {
    const auto& p = problems[i];
    const auto pr = sortedFor(result.rows, p.name);
    s << "\n## " << p.name << "\n\n" << p.description << ". Error: " << p.errorMeasure << ".\n";
    if (i < result.references.size() && result.references[i].dt > 0)
      mdReference(s, result.references[i], pr);
    mdTable(s, pr);
  }
  return s.str();
}

std::string referenceCsv(const std::vector<StudyReference>& refs) {
  std::ostringstream s;
  s << "problem,reference,dt,check_dt,check_difference\n";
  for (const auto& r : refs)
    s << r.problem << ',' << r.method << ',' << (r.dt > 0 ? num(r.dt) : "") << ','
      << (r.checkDt > 0 ? num(r.checkDt) : "") << ',' << (r.dt > 0 ? num(r.checkDifference) : "")
      << '\n';
  return s.str();
}

// A run as a point of the work-precision plot: its costs per simulated second, labelled
// with its dt (dopri5: its tolerance).
WorkPrecisionPoint plotPoint(const StudyRow& r) {
  return workPrecisionPoint({r.secondsPerSimSecond, r.secondsMin, r.secondsMax}, r.derivEvals,
                            r.simulated, r.error, r.stable,
                            pointLabel(r.dt <= 0, r.dt, r.tolerance));
}

// Draws DIR/<problem>.png for each problem; returns the plots written.
int drawPlots(const StudyResult& result, const fs::path& dir, bool quick) {
  int drawn = 0;
  const auto& problems = studyProblems();
  for (std::size_t i = 0; i < problems.size(); ++i) {
    const auto& p = problems[i];
    const auto pr = sortedFor(result.rows, p.name);
    const double duration = i < result.durations.size() ? result.durations[i] : 0.0;
    WorkPrecisionPlot plot;
    plot.title = "work-precision: " + p.name + " (" + num(duration) + " s" +
                 (quick ? ", --quick" : "") + ")";
    plot.ylabel = p.axisLabel;
    plot.timeLabel = "wall time per simulated second (s): median of " +
                     std::to_string(kMinTimedRuns) + " runs, bars min–max";
    for (const auto& name : integratorNames()) {
      WorkPrecisionSeries series{name, {}};
      for (const auto& r : pr)
        if (r.integrator == name) series.points.push_back(plotPoint(r));
      if (!series.points.empty()) plot.series.push_back(std::move(series));
    }
    if (drawWorkPrecisionPlot(plot, dir / (p.name + ".png"))) ++drawn;
  }
  return drawn;
}

// The scene-only options given without a scene: an InputError naming the first.
void checkNoSceneOptions(const StudyOptions& o) {
  for (const auto& [given, flag] :
       {std::pair{o.integratorsGiven, "--integrators"}, std::pair{o.dtsGiven, "--dts"},
        std::pair{o.toleranceGiven, "--tolerance"}, std::pair{o.durationGiven, "--duration"}})
    if (given)
      throw InputError(std::string(flag) +
                       ": applies to the study of a scene (partsim study SCENE.toml); without "
                       "one, study runs the reference problems");
}

fs::path makeOutputFolder(const StudyOptions& o) {
  const fs::path dir(o.outDir.empty() ? "output/study" : o.outDir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw InputError("study: cannot create output folder " + dir.string() + ": " + ec.message());
  return dir;
}

// The study with "study: problem k/n NAME" on stderr (a terminal, no --quiet).
StudyResult runWithProgress(const StudyOptions& o) {
  const bool showProgress = !o.quiet && ::isatty(2);
  const StudyResult result = runStudy(o.quick, [&](int k, int n, const std::string& name) {
    if (showProgress) std::fprintf(stderr, "\rstudy: problem %d/%d %-20s", k, n, name.c_str());
  });
  if (showProgress) std::fprintf(stderr, "\r%60s\r", "");
  return result;
}

void printSummary(const std::vector<StudyRow>& rows, const fs::path& dir, bool haveGnuplot,
                  int plots, double seconds) {
  long long unstable = 0;
  for (const auto& r : rows) unstable += r.stable ? 0 : 1;
  std::printf("study: %zu runs (%lld unstable) on %zu problems in %.1f s\n", rows.size(), unstable,
              studyProblems().size(), seconds);
  std::printf("  %s, %s, %s\n", (dir / "study.csv").string().c_str(),
              (dir / "study.md").string().c_str(), (dir / "reference.csv").string().c_str());
  if (haveGnuplot)
    std::printf("  %d work-precision plots: %s/<problem>.png\n", plots, dir.string().c_str());
  else
    std::printf(
        "  note: gnuplot is not installed, so the plots were skipped "
        "(apt-get install gnuplot-nox)\n");
}

}  // namespace

// Stages: options -> output folder -> the runs -> study.csv, study.md, reference.csv, plots
// -> summary.
int cmdStudy(const StudyOptions& o) {
  if (!o.scene.empty()) return cmdSceneStudy(o);
  checkNoSceneOptions(o);
  const Stopwatch total;
  const fs::path dir = makeOutputFolder(o);
  const StudyResult result = runWithProgress(o);
  writeStudyText(dir / "study.csv", csvText(result.rows));
  writeStudyText(dir / "study.md", mdText(result, o.quick));
  writeStudyText(dir / "reference.csv", referenceCsv(result.references));
  const bool haveGnuplot = findGnuplot();
  const int plots = haveGnuplot ? drawPlots(result, dir, o.quick) : 0;
  printSummary(result.rows, dir, haveGnuplot, plots, total.seconds());
  return kExitOk;
}

}  // namespace partsim
