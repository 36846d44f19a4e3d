#include "app/study_plot.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <sstream>

#include "io/atomic_file.h"
#include "io/integrator_style.h"

namespace partsim {

namespace fs = std::filesystem;

std::string studyNum(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

void writeStudyText(const fs::path& path, const std::string& text) {
  publishFile(writeTempFile(path.string(), text.data(), text.size()), path.string());
}

bool findGnuplot() {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "/usr/bin:/bin");
  std::string d;
  while (std::getline(dirs, d, ':'))
    if (!d.empty() && ::access((fs::path(d) / "gnuplot").c_str(), X_OK) == 0) return true;
  return false;
}

namespace {

std::string quoted(const std::string& s) {  // a gnuplot single-quoted string
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("''") : std::string(1, c);
  return q + "'";
}

std::string dquoted(const std::string& s) {  // a double-quoted data-file string
  std::string q = "\"";
  for (char c : s) q += c == '"' ? '\'' : c;
  return q + "\"";
}

std::string shellQuoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// The plot areas, in screen fractions (0 = left / bottom): both panels share the error axis
// range; the key sits below them.
constexpr double kTop = 0.90, kBottom = 0.31;
constexpr double kTimeLeft = 0.07, kTimeRight = 0.48, kEvalLeft = 0.565, kEvalRight = 0.975;

Rect areaOf(int width, int height, double left, double right) {
  const int x = static_cast<int>(std::lround(left * width));
  const int y = static_cast<int>(std::lround((1 - kTop) * height));
  return {x, y, static_cast<int>(std::lround(right * width)) - x,
          static_cast<int>(std::lround((1 - kBottom) * height)) - y};
}

// Whole decades around [lo, hi], `below` and `above` decades of room.
std::pair<double, double> decades(double lo, double hi, double below, double above) {
  if (!(lo > 0) || !std::isfinite(lo) || !(hi >= lo)) lo = hi = 1.0;
  return {std::pow(10.0, std::floor(std::log10(lo) - below)),
          std::pow(10.0, std::ceil(std::log10(hi) + above))};
}

struct Extent {
  double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
  void add(double v) {
    if (!(v > 0) || !std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return hi <= 0; }
};

// The guides of one panel: from the cheapest stable point's cost at the largest stable
// error, each as far right as the panel allows (0.45 decades kept for its label) or down
// to the bottom of the error axis.
std::vector<SlopeGuide> guidesFor(const PlotPanel& p, double xa, double ya) {
  std::vector<SlopeGuide> out;
  if (!(xa > 0) || !(ya > 0)) return out;
  for (int order : {1, 2, 4}) {
    const double kx = std::log10(p.x1 / xa) - 0.45;
    const double ky = std::log10(ya / p.y0) / order - 0.05;
    const double k = std::min(kx, ky);
    if (k < 0.2) continue;
    out.push_back({order, xa, ya, xa * std::pow(10.0, k), ya * std::pow(10.0, -order * k)});
  }
  return out;
}

}  // namespace

std::string pointLabel(bool adaptive, double dt, double tolerance) {
  char b[40];
  std::snprintf(b, sizeof b, adaptive ? "tol %.3g" : "%.3g", adaptive ? tolerance : dt);
  return b;
}

WorkPrecisionPoint workPrecisionPoint(const double (&seconds)[3], long long evals, double simulated,
                                      double error, bool stable, std::string label) {
  WorkPrecisionPoint pt;
  pt.seconds = seconds[0];
  pt.secondsMin = seconds[1];
  pt.secondsMax = seconds[2];
  pt.evals = simulated > 0 ? static_cast<double>(evals) / simulated : 0.0;
  pt.error = error;
  pt.stable = stable;
  pt.label = std::move(label);
  return pt;
}

std::pair<double, double> PlotPanel::pixel(double x, double y) const {
  const double u = (std::log10(x) - std::log10(x0)) / (std::log10(x1) - std::log10(x0));
  const double v = (std::log10(y) - std::log10(y0)) / (std::log10(y1) - std::log10(y0));
  return {area.x + u * area.w, area.y + area.h - v * area.h};
}

WorkPrecisionLayout workPrecisionLayout(const WorkPrecisionPlot& plot) {
  WorkPrecisionLayout l;
  Extent time, evals, error, stableTime, stableEvals;
  bool unstable = false;
  for (const auto& s : plot.series)
    for (const auto& pt : s.points) {
      for (double t : {pt.seconds, pt.secondsMin, pt.secondsMax}) time.add(t);
      evals.add(pt.evals);
      if (pt.stable && std::isfinite(pt.error) && pt.error > 0) {
        error.add(pt.error);
        stableTime.add(pt.seconds);
        stableEvals.add(pt.evals);
      }
      unstable = unstable || !pt.stable;
    }
  if (plot.tolerance > 0) error.add(plot.tolerance);
  if (error.empty()) error.add(1.0);
  const auto [y0, y1] = decades(error.lo, error.hi, 0.2, unstable ? 0.6 : 0.3);
  l.unstableY = y1 / std::pow(10.0, 0.25);
  const auto [t0, t1] = decades(time.lo, time.hi, 0.15, 0.45);
  const auto [e0, e1] = decades(evals.lo, evals.hi, 0.15, 0.45);
  l.time = {areaOf(l.width, l.height, kTimeLeft, kTimeRight), t0, t1, y0, y1};
  l.evals = {areaOf(l.width, l.height, kEvalLeft, kEvalRight), e0, e1, y0, y1};
  if (plot.slopeGuides && !error.empty()) {
    l.timeGuides = guidesFor(l.time, stableTime.lo, error.hi);
    l.evalGuides = guidesFor(l.evals, stableEvals.lo, error.hi);
  }
  return l;
}

namespace {

// The data file: for series i, block 2i its stable points and block 2i + 1 its unstable ones
// (at the height of the crosses), columns: time, error, time min, time max, evaluations,
// label; the last block the highlighted point.
std::string dataText(const WorkPrecisionPlot& p, const WorkPrecisionLayout& l) {
  std::ostringstream data;
  // A run that failed before its first step has no cost: drawn at the panels' left edges.
  const auto cost = [](double v, double edge) { return studyNum(v > 0 ? v : edge * 1.3); };
  const auto row = [&](const WorkPrecisionPoint& pt, double y) {
    data << cost(pt.seconds, l.time.x0) << ' ' << studyNum(y) << ' '
         << cost(pt.secondsMin > 0 ? pt.secondsMin : pt.seconds, l.time.x0) << ' '
         << cost(pt.secondsMax > 0 ? pt.secondsMax : pt.seconds, l.time.x0) << ' '
         << cost(pt.evals, l.evals.x0) << ' ' << dquoted(pt.label) << "\n";
  };
  for (const auto& s : p.series)
    for (bool stable : {true, false}) {
      data << "# " << s.name << (stable ? "" : " unstable") << "\n";
      bool any = false;
      for (const auto& pt : s.points) {
        const bool plotted =
            stable ? pt.stable && std::isfinite(pt.error) && pt.error > 0 : !pt.stable;
        if (!plotted) continue;
        row(pt, stable ? pt.error : l.unstableY);
        any = true;
      }
      if (!any) data << "nan nan nan nan nan \"\"\n";  // keeps the block (and its key entry)
      data << "\n\n";
    }
  data << "# highlighted\n";
  if (p.highlight)
    row(p.highlighted, p.highlighted.error);
  else
    data << "nan nan nan nan nan \"\"\n";
  return data.str();
}

void panelSetup(std::ostream& s, const PlotPanel& p, double left, double right,
                const std::string& xlabel, const std::string& ylabel,
                const std::vector<SlopeGuide>& guides) {
  s << "set lmargin at screen " << left << "\nset rmargin at screen " << right
    << "\nset tmargin at screen " << kTop << "\nset bmargin at screen " << kBottom << "\n"
    << "set xrange [" << studyNum(p.x0) << ":" << studyNum(p.x1) << "]\n"
    << "set yrange [" << studyNum(p.y0) << ":" << studyNum(p.y1) << "]\n"
    << "set xlabel " << quoted(xlabel) << " noenhanced\n"
    << "set ylabel " << quoted(ylabel) << " noenhanced\n"
    << "unset arrow\nunset label\n";
  const std::string guide = quoted(hexColor(kSlopeGuideColor));
  for (const auto& g : guides)
    s << "set arrow from " << studyNum(g.x0) << "," << studyNum(g.y0) << " to " << studyNum(g.x1)
      << "," << studyNum(g.y1) << " nohead dt 2 lw 1.5 lc rgb " << guide << " back\n"
      << "set label " << quoted("order " + std::to_string(g.order)) << " at " << studyNum(g.x1)
      << "," << studyNum(g.y1) << " offset 0.4,0.2 tc rgb " << guide << " font ',10' noenhanced\n";
}

// The plot clauses of one panel: x column 1 (time, with min–max bars; the key's integrator
// entries) or 5 (evaluations; the key's entries for the marks and lines).
std::string panelPlot(const WorkPrecisionPlot& p, const std::string& data, bool timePanel) {
  std::ostringstream s;
  const std::string x = timePanel ? "1" : "5";
  auto clause = [&, first = true](const std::string& text) mutable {
    s << (first ? "plot " : ", \\\n     ") << text;
    first = false;
  };
  bool anyUnstable = false;
  for (std::size_t i = 0; i < p.series.size(); ++i) {
    const auto& ser = p.series[i];
    const IntegratorStyle st = integratorStyle(ser.name);
    const std::string color = "lc rgb " + quoted(hexColor(st.rgb));
    const std::string pt = "pt " + std::to_string(gnuplotPointType(st.marker));
    const std::string stable = data + " index " + std::to_string(2 * i);
    const std::string unstable = data + " index " + std::to_string(2 * i + 1);
    clause(stable + " using " + x + ":2 with linespoints lw 2 " + pt + " ps 1.3 " + color +
           (timePanel ? " title " + quoted(ser.name) : " notitle"));
    if (timePanel)
      clause(stable + " using 1:2:3:4 with xerrorbars lw 1.2 pt 0 ps 0 " + color + " notitle");
    const bool hasUnstable = std::any_of(ser.points.begin(), ser.points.end(),
                                         [](const WorkPrecisionPoint& q) { return !q.stable; });
    anyUnstable = anyUnstable || hasUnstable;
    if (hasUnstable)
      clause(unstable + " using " + x + ":2 with points pt 2 ps 1.8 lw 2.5 " + color + " notitle");
    if (!p.pointLabels) continue;
    const std::string font =
        " font ',8' tc rgb " + quoted(hexColor(st.rgb)) + " noenhanced notitle";
    clause(stable + " using " + x + ":2:6 with labels left offset 0.5,0.55" + font);
    // Crosses crowd along the top: their labels run downwards, one column each.
    if (hasUnstable)
      clause(unstable + " using " + x + ":2:6 with labels rotate by -90 left offset 0,-0.9" + font);
  }
  const std::string grey = "lc rgb " + quoted(hexColor(kSlopeGuideColor));
  if (!timePanel && anyUnstable)
    clause("NaN with points pt 2 ps 1.8 lw 2.5 " + grey +
           " title 'unstable run: a cross in its integrator''s colour, at its cost, along the "
           "top'");
  if (!timePanel && p.slopeGuides)
    clause("NaN with lines dt 2 lw 1.5 " + grey +
           " title 'order p: error ∝ cost^-p (cost ∝ 1/h at order p)'");
  if (p.tolerance > 0)
    clause(studyNum(p.tolerance) + " with lines dt 4 lw 2 lc rgb '#999999' " +
           (timePanel ? "notitle" : "title " + quoted(p.toleranceLabel)));
  if (p.highlight)
    clause(data + " index " + std::to_string(2 * p.series.size()) + " using " + x +
           ":2 with points pt 6 ps 4 lw 3 lc rgb 'red' " +
           (timePanel ? "notitle" : "title " + quoted(p.highlightLabel)));
  s << "\n";
  return s.str();
}

std::string script(const WorkPrecisionPlot& p, const WorkPrecisionLayout& l,
                   const std::string& terminal, const std::string& dataPath,
                   const std::string& pngPath) {
  std::ostringstream s;
  const std::string data = quoted(dataPath);
  s << "set terminal " << terminal << " size " << l.width << "," << l.height
    << (terminal == "pngcairo" ? " font 'DejaVu Sans,11'" : "") << "\n"
    << "set encoding utf8\nset output " << quoted(pngPath) << "\n"
    << "set multiplot title " << quoted(p.title) << " noenhanced font ',14'\n"
    << "set logscale xy\nset format x '10^{%L}'\nset format y '10^{%L}'\n"
    << "set grid lc rgb '#d8d8d8'\n"
    << "set key at screen 0.5," << kBottom - 0.085
    << " center top horizontal maxrows 2 noenhanced samplen 2.5 width 1\n";
  panelSetup(s, l.time, kTimeLeft, kTimeRight, p.timeLabel, p.ylabel, l.timeGuides);
  s << panelPlot(p, data, true) << "set key at screen 0.5," << kBottom - 0.15
    << " center top horizontal maxcols 2 noenhanced samplen 2.5 width 1\n";
  panelSetup(s, l.evals, kEvalLeft, kEvalRight,
             "derivative evaluations per simulated second (deterministic)", p.ylabel, l.evalGuides);
  s << panelPlot(p, data, false) << "unset multiplot\n";
  return s.str();
}

}  // namespace

bool drawWorkPrecisionPlot(const WorkPrecisionPlot& p, const fs::path& png) {
  const WorkPrecisionLayout l = workPrecisionLayout(p);
  const std::string data = dataText(p, l);
  const fs::path base = png.parent_path() / png.stem();
  const std::string dataTmp = writeTempFile(base.string() + ".dat", data.data(), data.size());
  const std::string pngTmp = tempPathFor(png.string());
  bool ok = false;
  for (const char* term : {"pngcairo", "png"}) {
    const std::string text = script(p, l, term, dataTmp, pngTmp);
    const std::string scriptTmp = writeTempFile(base.string() + ".gp", text.data(), text.size());
    const std::string cmd = "gnuplot " + shellQuoted(scriptTmp) + " >/dev/null 2>&1";
    ok = std::system(cmd.c_str()) == 0 && fs::exists(pngTmp) && fs::file_size(pngTmp) > 0;
    removeQuietly(scriptTmp);
    if (ok) break;
    removeQuietly(pngTmp);
  }
  removeQuietly(dataTmp);
  if (!ok) {
    std::fprintf(stderr, "partsim: warning: study: gnuplot failed to draw %s\n",
                 png.string().c_str());
    return false;
  }
  publishFile(pngTmp, png.string());
  return true;
}

}  // namespace partsim
