// study_plot.h — what both kinds of `partsim study` (reference problems, a user's scene)
// write: numbers as text, files written to a temporary name and renamed, and
// work-precision plots drawn by gnuplot (error against wall time, log-log, one line per
// integrator, unstable runs as crosses along the top).
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace partsim {

std::string studyNum(double v);  // %.6g; "inf" for infinities
void writeStudyText(const std::filesystem::path& path, const std::string& text);
bool findGnuplot();  // gnuplot on PATH

struct WorkPrecisionSeries {
  std::string name;
  std::vector<std::pair<double, double>> points;  // (seconds per simulated second, error)
};

struct WorkPrecisionPlot {
  std::string title, ylabel = "max error over the run";
  std::vector<WorkPrecisionSeries> series;
  std::vector<double> unstable;  // x of each unstable run (drawn as a cross at the top)
  double tolerance = 0.0;        // > 0: a dashed horizontal line
  std::string toleranceLabel;
  bool highlight = false;  // a ring around one point (the recommendation)
  std::pair<double, double> highlighted{0, 0};
  std::string highlightLabel;
};

// Draws `png` (temporary name, then renamed); false, with a message on stderr, if gnuplot
// failed.
bool drawWorkPrecisionPlot(const WorkPrecisionPlot& plot, const std::filesystem::path& png);

}  // namespace partsim
