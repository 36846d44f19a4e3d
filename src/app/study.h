// study.h — `partsim study`: every integrator on reference problems with known answers,
// over a sweep of steps (dopri5: of tolerances), measuring accuracy against cost.
// runStudy() does the runs; cmd_study.cpp writes study.csv, study.md, reference.csv and the
// plots. With a SCENE, `partsim study SCENE.toml` studies that scene instead
// (scene_study.h).
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace partsim {

struct StudyOptions {
  std::string scene;   // "" = the reference problems; else the scene to study
  std::string outDir;  // "" = output/study (reference problems) or output/<name>-study
  bool quick = false;  // fewer steps and shorter runs (for tests)
  bool quiet = false;  // no progress on stderr
  // Scene study only (InputError when given without a scene):
  std::string integrators;  // comma list, "" = all that apply to the scene
  std::string dts;          // comma list of steps (s), "" = the scene's dt × 4 … 1/8
  double tolerance = 1e-3;  // m, worst frame's RMS position error
  double duration = 0.0;    // simulated seconds, 0 = min(scene duration, 2 s)
  bool integratorsGiven = false, dtsGiven = false, toleranceGiven = false, durationGiven = false;
};

// One run: an integrator at one dt (or, for dopri5, one tolerance) on one problem.
struct StudyRow {
  std::string problem, integrator;
  double dt = 0.0;                   // 0 for dopri5 (adaptive)
  double tolerance = 0.0;            // dopri5 only, else 0
  double error = 0.0;                // max over the run vs the reference (inf when unstable)
  double secondsPerSimSecond = 0.0;  // wall time of the stepping, median of the timed runs
  double secondsMin = 0.0, secondsMax = 0.0;  // the fastest and the slowest of them
  int timedRuns = 0;                          // kMinTimedRuns (timing_stats.h)
  double simulated = 0.0;  // simulated seconds reached (less than the duration when unstable)
  long long derivEvals = 0;
  long long cgIterations = 0;  // implicit-euler only
  bool stable = true;
  double energyDrift = -1.0;  // max |E - E0| / |E0| (orbit only; -1: not measured)
  double maxError = -1.0;     // cloth-drape: max over the run and the nodes (-1: not measured)
  std::string note;           // why it was marked unstable
};

struct StudyProblemInfo {
  std::string name, description, errorMeasure;
  std::string axisLabel;  // the error's definition and unit, short enough for a plot's axis
};

// How a problem's reference was obtained and checked: a closed form, or a fine-step run
// whose own error is estimated by the same run at twice the step.
struct StudyReference {
  std::string problem;
  std::string method = "closed form";  // or an integrator name
  double dt = 0.0, checkDt = 0.0;      // 0: closed form
  double checkDifference = 0.0;        // the error measure of the run at checkDt vs the one at dt
};

const std::vector<StudyProblemInfo>& studyProblems();

struct StudyResult {
  std::vector<StudyRow> rows;
  std::vector<StudyReference> references;  // one per problem, in studyProblems() order
  std::vector<double> durations;           // simulated seconds of each problem's runs
};

// Runs the whole study; progress(k, n, problem) is called before each problem.
StudyResult runStudy(bool quick, const std::function<void(int, int, const std::string&)>& progress);

int cmdStudy(const StudyOptions& o);

}  // namespace partsim
