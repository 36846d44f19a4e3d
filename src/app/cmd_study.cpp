// cmd_study.cpp — `partsim study [-o DIR] [--quick] [--quiet]`: runs the study (study.cpp)
// and writes DIR/study.csv, DIR/study.md and, when gnuplot is installed, one work-precision
// plot per problem (DIR/<problem>.png: error vs wall time, log-log, one line per
// integrator, unstable runs as crosses along the top). Every file is written to a
// temporary name and renamed.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>

#include "app/study.h"
#include "core/error.h"
#include "core/stopwatch.h"
#include "io/atomic_file.h"

namespace partsim {

namespace {

namespace fs = std::filesystem;

std::string num(double v) {
  if (std::isinf(v)) return "inf";
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

void writeText(const fs::path& path, const std::string& text) {
  publishFile(writeTempFile(path.string(), text.data(), text.size()), path.string());
}

std::string csvText(const std::vector<StudyRow>& rows) {
  std::ostringstream s;
  s << "problem,integrator,dt,tolerance,error,seconds_per_sim_second,deriv_evals,cg_iterations,"
       "stable\n";
  for (const auto& r : rows)
    s << r.problem << ',' << r.integrator << ',' << (r.dt > 0 ? num(r.dt) : "") << ','
      << (r.tolerance > 0 ? num(r.tolerance) : "") << ',' << num(r.error) << ','
      << num(r.secondsPerSimSecond) << ',' << r.derivEvals << ',' << r.cgIterations << ','
      << (r.stable ? 1 : 0) << '\n';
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

std::string mdText(const std::vector<StudyRow>& rows, bool quick) {
  std::ostringstream s;
  s << "# partsim study" << (quick ? " (--quick)" : "") << "\n\n"
    << "Every integrator on reference problems with known answers. error: the largest error "
       "over the run; time: wall time of the stepping per simulated second (median of 3); "
       "unstable: the run blew up (checkStable, or a non-finite/huge error).\n";
  for (const auto& p : studyProblems()) {
    const auto pr = sortedFor(rows, p.name);
    const bool drift =
        std::any_of(pr.begin(), pr.end(), [](auto& r) { return r.energyDrift >= 0; });
    s << "\n## " << p.name << "\n\n" << p.description << ". Error: " << p.errorMeasure << ".\n\n";
    s << "| integrator | dt (s) | tolerance | error | s per sim s | deriv evals | CG iterations | "
         "stable |"
      << (drift ? " energy drift |" : "") << "\n";
    s << "|---|---|---|---|---|---|---|---|" << (drift ? "---|" : "") << "\n";
    for (const auto& r : pr) {
      s << "| " << r.integrator << " | " << (r.dt > 0 ? num(r.dt) : "-") << " | "
        << (r.tolerance > 0 ? num(r.tolerance) : "-") << " | " << (r.stable ? num(r.error) : "-")
        << " | " << num(r.secondsPerSimSecond) << " | " << r.derivEvals << " | " << r.cgIterations
        << " | " << (r.stable ? "yes" : "**no**") << " |";
      if (drift) s << ' ' << (r.energyDrift >= 0 ? num(r.energyDrift) : "-") << " |";
      s << "\n";
    }
  }
  return s.str();
}

bool findGnuplot() {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "/usr/bin:/bin");
  std::string d;
  while (std::getline(dirs, d, ':'))
    if (!d.empty() && ::access((fs::path(d) / "gnuplot").c_str(), X_OK) == 0) return true;
  return false;
}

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

// The gnuplot script of one problem's plot; data: one block per integrator (stable runs:
// time error), then one block of unstable runs (time, plotted at `top`).
std::string plotScript(const std::string& terminal, const std::string& title,
                       const std::string& dataPath, const std::string& pngPath,
                       const std::vector<std::string>& names, double top, bool anyUnstable) {
  std::ostringstream s;
  s << "set terminal " << terminal << " size 900,600\n"
    << "set output " << quoted(pngPath) << "\n"
    << "set title " << quoted(title) << "\n"
    << "set logscale xy\nset format x '10^{%L}'\nset format y '10^{%L}'\n"
    << "set xlabel 'wall time per simulated second (s)'\n"
    << "set ylabel 'max error over the run'\n"
    << "set grid\nset key outside right top\n"
    << "set yrange [:" << num(top * 3) << "]\n"
    << "plot ";
  for (std::size_t i = 0; i < names.size(); ++i)
    s << (i ? ", \\\n     " : "") << quoted(dataPath) << " index " << i
      << " using 1:2 with linespoints lw 2 pt 7 ps 1 title " << quoted(names[i]);
  if (anyUnstable)
    s << ", \\\n     " << quoted(dataPath) << " index " << names.size()
      << " using 1:2 with points pt 2 ps 2 lw 2 lc rgb 'black' title 'unstable'";
  s << "\n";
  return s.str();
}

// Draws DIR/<problem>.png for each problem; returns the plots written.
int drawPlots(const std::vector<StudyRow>& rows, const fs::path& dir) {
  int drawn = 0;
  for (const auto& p : studyProblems()) {
    const auto pr = sortedFor(rows, p.name);
    std::vector<std::string> names;
    for (const auto& r : pr)
      if (names.empty() || names.back() != r.integrator) names.push_back(r.integrator);
    double top = 0.0;
    for (const auto& r : pr)
      if (r.stable) top = std::max(top, r.error);
    if (top <= 0) top = 1.0;
    std::ostringstream data;
    bool anyUnstable = false;
    for (const auto& n : names) {
      data << "# " << n << "\n";
      bool any = false;
      for (const auto& r : pr)
        if (r.integrator == n && r.stable && r.error > 0) {
          data << num(std::max(r.secondsPerSimSecond, 1e-9)) << ' ' << num(r.error) << "\n";
          any = true;
        }
      if (!any) data << "nan nan\n";  // keeps the block (and its key entry)
      data << "\n\n";
    }
    data << "# unstable\n";
    for (const auto& r : pr)
      if (!r.stable) {
        data << num(std::max(r.secondsPerSimSecond, 1e-9)) << ' ' << num(top * 2) << "\n";
        anyUnstable = true;
      }
    const fs::path png = dir / (p.name + ".png");
    const std::string dataTmp =
        writeTempFile((dir / (p.name + ".dat")).string(), data.str().data(), data.str().size());
    const std::string pngTmp = tempPathFor(png.string());
    bool ok = false;
    for (const char* term : {"pngcairo", "png"}) {
      const std::string script =
          plotScript(term, "work-precision: " + p.name, dataTmp, pngTmp, names, top, anyUnstable);
      const std::string scriptTmp =
          writeTempFile((dir / (p.name + ".gp")).string(), script.data(), script.size());
      const std::string cmd = "gnuplot " + shellQuoted(scriptTmp) + " >/dev/null 2>&1";
      ok = std::system(cmd.c_str()) == 0 && fs::exists(pngTmp) && fs::file_size(pngTmp) > 0;
      removeQuietly(scriptTmp);
      if (ok) break;
      removeQuietly(pngTmp);
    }
    removeQuietly(dataTmp);
    if (!ok) {
      std::fprintf(stderr, "partsim study: gnuplot failed to draw %s\n", png.string().c_str());
      continue;
    }
    publishFile(pngTmp, png.string());
    ++drawn;
  }
  return drawn;
}

}  // namespace

int cmdStudy(const StudyOptions& o) {
  const Stopwatch total;
  const fs::path dir(o.outDir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw InputError("study: cannot create output folder " + dir.string() + ": " + ec.message());

  const bool showProgress = !o.quiet && ::isatty(2);
  const auto rows = runStudy(o.quick, [&](int k, int n, const std::string& name) {
    if (showProgress) std::fprintf(stderr, "\rstudy: problem %d/%d %-20s", k, n, name.c_str());
  });
  if (showProgress) std::fprintf(stderr, "\r%60s\r", "");

  writeText(dir / "study.csv", csvText(rows));
  writeText(dir / "study.md", mdText(rows, o.quick));
  int plots = 0;
  const bool haveGnuplot = findGnuplot();
  if (haveGnuplot) plots = drawPlots(rows, dir);

  long long unstable = 0;
  for (const auto& r : rows) unstable += r.stable ? 0 : 1;
  std::printf("study: %zu runs (%lld unstable) on %zu problems in %.1f s\n", rows.size(), unstable,
              studyProblems().size(), total.seconds());
  std::printf("  %s, %s\n", (dir / "study.csv").string().c_str(),
              (dir / "study.md").string().c_str());
  if (haveGnuplot)
    std::printf("  %d work-precision plots: %s/<problem>.png\n", plots, dir.string().c_str());
  else
    std::printf(
        "  note: gnuplot is not installed, so the plots were skipped "
        "(apt-get install gnuplot-nox)\n");
  return kExitOk;
}

}  // namespace partsim
