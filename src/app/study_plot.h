// study_plot.h — what both kinds of `partsim study` (reference problems, a user's scene)
// write: numbers as text, files written to a temporary name and renamed, and
// work-precision plots drawn by gnuplot. A plot has two panels side by side, both log–log
// with the same error axis: error against wall time per simulated second (the median of
// the timed runs, bars from the fastest to the slowest) and error against derivative
// evaluations per simulated second (SciML's work-precision diagrams; evaluations are
// deterministic, so that panel does not move between runs). Each integrator keeps its colour
// and marker (io/integrator_style.h); each point is labelled with its dt (dopri5: its
// tolerance); unstable runs are crosses in their integrator's colour along the top, at their
// cost; dashed slope guides show what a method of order 1, 2 and 4 follows when the cost is
// proportional to 1/h (error ∝ cost^-p).
//
// The geometry is fixed and exposed (workPrecisionLayout), so tests can find a point's
// pixel: each panel's plot area is set in screen fractions and its ranges are whole decades.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "io/image_draw.h"

namespace partsim {

std::string studyNum(double v);  // %.6g; "inf" for infinities
void writeStudyText(const std::filesystem::path& path, const std::string& text);
bool findGnuplot();  // gnuplot on PATH

struct WorkPrecisionPoint {
  double seconds = 0.0;                       // wall time per simulated second: the median
  double secondsMin = 0.0, secondsMax = 0.0;  // the fastest and slowest timed run
  double evals = 0.0;                         // derivative evaluations per simulated second
  double error = 0.0;                         // unused when unstable
  bool stable = true;
  std::string label;  // written beside the point: its dt, or dopri5's tolerance
};

// The label beside a point: "tol 1e-06" for an adaptive run, else its dt in 3 digits.
std::string pointLabel(bool adaptive, double dt, double tolerance);

// A point from a run's timing (median, min, max of the wall time per simulated second), its
// derivative evaluations over the `simulated` seconds it reached, its error and its label.
WorkPrecisionPoint workPrecisionPoint(const double (&seconds)[3], long long evals, double simulated,
                                      double error, bool stable, std::string label);

struct WorkPrecisionSeries {
  std::string name;  // the integrator (its colour and marker)
  std::vector<WorkPrecisionPoint> points;
};

struct WorkPrecisionPlot {
  std::string title;
  std::string ylabel = "max error over the run";  // the error's definition and unit
  std::string timeLabel = "wall time per simulated second (s)";
  std::vector<WorkPrecisionSeries> series;
  double tolerance = 0.0;  // > 0: a dashed horizontal line
  std::string toleranceLabel;
  bool highlight = false;  // a ring around one point (the recommendation)
  WorkPrecisionPoint highlighted;
  std::string highlightLabel;
  bool slopeGuides = true, pointLabels = true;
};

// One panel: its plot area in pixels and its data ranges (whole decades, log axes).
struct PlotPanel {
  Rect area;  // the plot area (inside the axes), pixels, y down
  double x0 = 1, x1 = 10, y0 = 1, y1 = 10;
  // The pixel of data point (x, y) (fractional; y down).
  std::pair<double, double> pixel(double x, double y) const;
};

// A slope guide: a dashed segment from (x0, y0) to (x1, y1) in data coordinates,
// y1 / y0 = (x1 / x0)^-order.
struct SlopeGuide {
  int order = 1;
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

struct WorkPrecisionLayout {
  int width = 1500, height = 780;
  PlotPanel time, evals;
  double unstableY = 0.0;  // the error axis value of the crosses (above every stable error)
  std::vector<SlopeGuide> timeGuides, evalGuides;
};

WorkPrecisionLayout workPrecisionLayout(const WorkPrecisionPlot& plot);

inline constexpr std::array<std::uint8_t, 3> kSlopeGuideColor{0x55, 0x55, 0x55};

// Draws `png` (temporary name, then renamed); false, with a message on stderr, if gnuplot
// failed.
bool drawWorkPrecisionPlot(const WorkPrecisionPlot& plot, const std::filesystem::path& png);

}  // namespace partsim
