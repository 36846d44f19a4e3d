// study.h — `partsim study`: every integrator on reference problems with known answers,
// over a sweep of steps (dopri5: of tolerances), measuring accuracy against cost.
// runStudy() does the runs; cmd_study.cpp writes study.csv, study.md and the plots.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace partsim {

struct StudyOptions {
  std::string outDir = "output/study";
  bool quick = false;  // fewer steps and shorter runs (for tests)
  bool quiet = false;  // no progress on stderr
};

// One run: an integrator at one dt (or, for dopri5, one tolerance) on one problem.
struct StudyRow {
  std::string problem, integrator;
  double dt = 0.0;                   // 0 for dopri5 (adaptive)
  double tolerance = 0.0;            // dopri5 only, else 0
  double error = 0.0;                // max over the run vs the reference (inf when unstable)
  double secondsPerSimSecond = 0.0;  // wall time of the stepping, median of 3 repeats
  long long derivEvals = 0;
  long long cgIterations = 0;  // implicit-euler only
  bool stable = true;
  double energyDrift = -1.0;  // max |E - E0| / |E0| (orbit only; -1: not measured)
  std::string note;           // why it was marked unstable
};

struct StudyProblemInfo {
  std::string name, description, errorMeasure;
};

const std::vector<StudyProblemInfo>& studyProblems();

// Runs the whole study; progress(k, n, problem) is called before each problem.
std::vector<StudyRow> runStudy(bool quick,
                               const std::function<void(int, int, const std::string&)>& progress);

int cmdStudy(const StudyOptions& o);

}  // namespace partsim
