#include "app/study_plot.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <sstream>

#include "io/atomic_file.h"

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

std::string shellQuoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

double xOf(double seconds) { return std::max(seconds, 1e-9); }

// The data file: one block per series, then the unstable runs, then the highlighted point.
std::string dataText(const WorkPrecisionPlot& p, double top) {
  std::ostringstream data;
  for (const auto& s : p.series) {
    data << "# " << s.name << "\n";
    bool any = false;
    for (const auto& [x, y] : s.points)
      if (std::isfinite(y) && y > 0) {
        data << studyNum(xOf(x)) << ' ' << studyNum(y) << "\n";
        any = true;
      }
    if (!any) data << "nan nan\n";  // keeps the block (and its key entry)
    data << "\n\n";
  }
  data << "# unstable\n";
  for (double x : p.unstable) data << studyNum(xOf(x)) << ' ' << studyNum(top * 2) << "\n";
  if (p.unstable.empty()) data << "nan nan\n";
  data << "\n\n# highlighted\n";
  if (p.highlight)
    data << studyNum(xOf(p.highlighted.first)) << ' ' << studyNum(p.highlighted.second) << "\n";
  else
    data << "nan nan\n";
  return data.str();
}

std::string script(const WorkPrecisionPlot& p, const std::string& terminal,
                   const std::string& dataPath, const std::string& pngPath,
                   const double (&range)[2]) {
  std::ostringstream s;
  s << "set terminal " << terminal << " size 900,720\n"
    << "set output " << quoted(pngPath) << "\n"
    << "set title " << quoted(p.title) << " noenhanced\n"
    << "set logscale xy\nset format x '10^{%L}'\nset format y '10^{%L}'\n"
    << "set xlabel 'wall time per simulated second (s)'\n"
    << "set ylabel " << quoted(p.ylabel) << "\n"
    << "set grid\nset key below noenhanced\n"
    << "set yrange [" << studyNum(range[0]) << ":" << studyNum(range[1]) << "]\n"
    << "plot ";
  const std::size_t n = p.series.size();
  for (std::size_t i = 0; i < n; ++i)
    s << (i ? ", \\\n     " : "") << quoted(dataPath) << " index " << i
      << " using 1:2 with linespoints lw 2 pt 7 ps 1 title " << quoted(p.series[i].name);
  if (!p.unstable.empty())
    s << ", \\\n     " << quoted(dataPath) << " index " << n
      << " using 1:2 with points pt 2 ps 2 lw 2 lc rgb 'black' title 'unstable'";
  if (p.tolerance > 0)
    s << ", \\\n     " << studyNum(p.tolerance) << " with lines dt 2 lw 2 lc rgb 'gray40' title "
      << quoted(p.toleranceLabel);
  if (p.highlight)
    s << ", \\\n     " << quoted(dataPath) << " index " << n + 1
      << " using 1:2 with points pt 6 ps 4 lw 3 lc rgb 'red' title " << quoted(p.highlightLabel);
  s << "\n";
  return s.str();
}

}  // namespace

bool drawWorkPrecisionPlot(const WorkPrecisionPlot& p, const fs::path& png) {
  double top = std::max(0.0, p.tolerance);
  double bottom = p.tolerance > 0 ? p.tolerance : std::numeric_limits<double>::infinity();
  for (const auto& s : p.series)
    for (const auto& pt : s.points)
      if (std::isfinite(pt.second) && pt.second > 0) {
        top = std::max(top, pt.second);
        bottom = std::min(bottom, pt.second);
      }
  if (top <= 0) top = 1.0;
  if (!std::isfinite(bottom) || bottom >= top) bottom = top / 10;
  const std::string data = dataText(p, top);
  const double range[2] = {bottom / 3, top * 3};
  const fs::path base = png.parent_path() / png.stem();
  const std::string dataTmp = writeTempFile(base.string() + ".dat", data.data(), data.size());
  const std::string pngTmp = tempPathFor(png.string());
  bool ok = false;
  for (const char* term : {"pngcairo", "png"}) {
    const std::string text = script(p, term, dataTmp, pngTmp, range);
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
