// cmd_diff_dirs.cpp — `partsim diff DIR_A DIR_B`: compares frame_*.png frame by frame (the
// same metrics and thresholds as the two-image form, per frame), prints a table and a summary
// line, and writes a contact sheet of the worst frames (rows of A | B | difference).
// Exit 0 when every frame passes, 1 when any fails (a frame in one folder only, an unreadable
// frame or a size mismatch fails that frame), 2 on bad input (a missing folder, a folder
// without frames, a folder and a file).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <thread>
#include <vector>

#include "app/diff_report.h"
#include "app/review_commands.h"
#include "core/error.h"
#include "io/contact_sheet.h"
#include "io/image_diff.h"
#include "io/png.h"

namespace partsim {

namespace fs = std::filesystem;

namespace {

bool isFrameName(const std::string& n) {
  return n.size() > 10 && n.rfind("frame_", 0) == 0 && n.compare(n.size() - 4, 4, ".png") == 0;
}

std::vector<std::string> listFrames(const std::string& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string n = it->path().filename().string();
    std::error_code ec2;
    if (isFrameName(n) && it->is_regular_file(ec2)) names.push_back(n);
  }
  if (ec) throw InputError("diff: cannot list folder '" + dir + "': " + ec.message());
  return names;
}

void compareOne(FrameResult& r, const DiffOptions& o) {
  if (!r.inA || !r.inB) {
    r.failures.push_back({"missing", std::string("missing from ") +
                                         (r.inA ? "B (" + o.b + ")" : "A (" + o.a + ")")});
    return;
  }
  Image a, b;
  try {
    a = readPng((fs::path(o.a) / r.name).string());
    b = readPng((fs::path(o.b) / r.name).string());
  } catch (const std::exception& e) {
    r.failures.push_back({"unreadable", e.what()});
    return;
  }
  evaluatePair(r, a, b, o);
}

void compareAll(std::vector<FrameResult>& results, const DiffOptions& o) {
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  const unsigned workers =
      std::min<unsigned>(std::min(hw, 8u), static_cast<unsigned>(results.size()));
  std::atomic<std::size_t> next{0};
  auto work = [&] {
    for (std::size_t i = next++; i < results.size(); i = next++) compareOne(results[i], o);
  };
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < workers; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
}

std::string psnrText(double psnr) {
  char buf[32];
  if (std::isinf(psnr))
    std::snprintf(buf, sizeof buf, "inf");
  else
    std::snprintf(buf, sizeof buf, "%.2f", psnr);
  return buf;
}

// Worse first: lower PSNR, then more differing pixels, then larger max, then by name.
bool worse(const FrameResult& x, const FrameResult& y) {
  if (x.m.psnr != y.m.psnr) return x.m.psnr < y.m.psnr;
  if (x.m.differing != y.m.differing) return x.m.differing > y.m.differing;
  if (x.m.maxDiff != y.m.maxDiff) return x.m.maxDiff > y.m.maxDiff;
  return x.name < y.name;
}

// One row per frame (failing frames only with --failures-only); an ssim column (the low
// percentile) when --min-ssim is given; after the result, why a frame failed.
void printTable(const std::vector<FrameResult>& results, const DiffOptions& o) {
  int w = static_cast<int>(std::string("frame").size());
  for (const auto& r : results) w = std::max(w, static_cast<int>(r.name.size()));
  const bool ssim = o.minSsim.has_value();
  std::printf("%-*s  %8s  %9s  %4s  %10s  %s%s\n", w, "frame", "psnr", "rmse", "max", "differing",
              ssim ? "ssim_low  " : "", "result");
  for (const auto& r : results) {
    if (o.failuresOnly && r.pass()) continue;
    std::printf("%-*s  ", w, r.name.c_str());
    if (r.compared)
      std::printf("%8s  %9.3f  %4d  %10zu  ", psnrText(r.m.psnr).c_str(), r.m.rmse, r.m.maxDiff,
                  r.m.differing);
    else
      std::printf("%8s  %9s  %4s  %10s  ", "-", "-", "-", "-");
    if (ssim && r.ssim)
      std::printf("%8.4f  ", r.ssim->low);
    else if (ssim)
      std::printf("%8s  ", "-");
    if (r.pass())
      std::printf("pass\n");
    else
      std::printf("FAIL  %s\n", r.reasonText().c_str());
  }
}

std::string sheetPathFor(const DiffSheetOptions& s) {
  return s.path.empty() ? std::string(kDefaultDiffSheet) : s.path;
}

// Rows of A | B | diff for the worst compared frames. Returns the number of rows written.
int writeSheet(const std::string& path, const std::vector<const FrameResult*>& worst,
               const DiffOptions& o) {
  std::vector<Image> cells;
  std::vector<std::string> labels;
  int cellWidth = kDiffSheetMaxCellWidth;
  for (const FrameResult* r : worst) {
    Image a = readPng((fs::path(o.a) / r->name).string());
    Image b = readPng((fs::path(o.b) / r->name).string());
    if (cells.empty()) cellWidth = std::min(cellWidth, a.width);  // never enlarge
    Image d = diffImage(a, b, DiffRule{o.threshold, o.aaTolerant});
    cells.push_back(std::move(a));
    cells.push_back(std::move(b));
    cells.push_back(std::move(d));
    labels.push_back(r->name + "  A " + (r->pass() ? "pass" : "FAIL"));
    labels.push_back("B");
    labels.push_back("diff psnr=" + psnrText(r->m.psnr) +
                     " differing=" + std::to_string(r->m.differing));
  }
  writePng(path, makeContactSheet(cells, 3, cellWidth, labels));
  return static_cast<int>(worst.size());
}

// The sheet's path, checked before any frame is read: --diff does not apply to folders, and
// the sheet's folder must exist.
std::string checkSheetOptions(const DiffOptions& o, const DiffSheetOptions& sheet) {
  if (!o.diffOut.empty())
    throw InputError("diff: --diff applies to two images; for two folders use --sheet OUT.png");
  const std::string sheetPath = sheetPathFor(sheet);
  if (sheet.rows < 0) throw InputError("--sheet-rows: must be 0 or more");
  if (sheet.rows > 0) {
    const fs::path parent = fs::path(sheetPath).parent_path();
    std::error_code ec;
    if (!parent.empty() && !fs::is_directory(parent, ec))
      throw InputError("--sheet: folder '" + parent.string() + "' does not exist");
  }
  return sheetPath;
}

// One result per frame name in either folder, by name (InputError if a folder has none).
std::vector<FrameResult> frameUnion(const DiffOptions& o) {
  const std::vector<std::string> inA = listFrames(o.a), inB = listFrames(o.b);
  if (inA.empty()) throw InputError("diff: no frame_*.png in folder '" + o.a + "'");
  if (inB.empty()) throw InputError("diff: no frame_*.png in folder '" + o.b + "'");
  std::map<std::string, FrameResult> byName;
  auto entry = [&](const std::string& n) -> FrameResult& {
    auto [it, added] = byName.try_emplace(n);
    if (added) it->second.inA = it->second.inB = false;
    return it->second;
  };
  for (const auto& n : inA) entry(n).inA = true;
  for (const auto& n : inB) entry(n).inB = true;
  std::vector<FrameResult> results;
  for (auto& [name, r] : byName) {
    r.name = name;
    results.push_back(r);
  }
  return results;
}

// The summary line and the failed frames.
void printSummary(const DiffRun& run, const DiffOptions& o) {
  std::printf("summary: frames=%zu compared=%zu failed=%zu missing=%zu", run.frames.size(),
              run.compared(), run.failed(), run.missing());
  if (run.worst)
    std::printf(" worst=%s %s", run.worst->name.c_str(), formatMetrics(run.worst->m).c_str());
  else
    std::printf(" worst=none");
  std::printf(" threshold=%d result=%s\n", o.threshold, run.failed() == 0 ? "pass" : "fail");
  if (run.failed() > 0) {
    std::printf("failed:");
    for (const auto& r : run.frames)
      if (!r.pass()) std::printf(" %s", r.name.c_str());
    std::printf("\n");
  }
}

// The contact sheet of the sheet.rows worst frames (`compared` is worst first), written when
// it was asked for (--sheet or --sheet-rows) or when a frame failed. Returns its path, or ""
// when none was written; `note` says why not (or where it went).
std::string writeWorstSheet(const std::string& sheetPath, const DiffSheetOptions& sheet,
                            const std::vector<const FrameResult*>& compared, bool anyFailed,
                            const DiffOptions& o, std::string& note) {
  const bool asked = !sheet.path.empty() || sheet.rowsGiven;
  if (sheet.rows <= 0 || (!asked && !anyFailed)) return "";
  if (compared.empty()) {
    note = "sheet: not written (no pair of frames could be compared)";
    return "";
  }
  const std::vector<const FrameResult*> worst(
      compared.begin(),
      compared.begin() +
          std::min<std::ptrdiff_t>(sheet.rows, static_cast<std::ptrdiff_t>(compared.size())));
  const int rows = writeSheet(sheetPath, worst, o);
  note = "sheet: " + sheetPath + " (" + std::to_string(rows) + " worst frame" +
         (rows == 1 ? "" : "s") + ": A | B | diff)";
  return sheetPath;
}

// Stages: check the options -> list both folders -> compare every frame (in parallel) ->
// sheet of the worst frames -> table and summary (or JSON) -> JUnit.
int diffDirs(const DiffOptions& o, const DiffSheetOptions& sheet) {
  const std::string sheetPath = checkSheetOptions(o, sheet);
  checkJunitPath(o);
  DiffRun run;
  run.mode = "folders";
  run.frames = frameUnion(o);
  compareAll(run.frames, o);

  std::vector<const FrameResult*> compared;
  for (const auto& r : run.frames)
    if (r.compared) compared.push_back(&r);
  std::sort(compared.begin(), compared.end(),
            [](const FrameResult* x, const FrameResult* y) { return worse(*x, *y); });
  if (!compared.empty()) run.worst = compared.front();
  std::string note;
  run.sheet = writeWorstSheet(sheetPath, sheet, compared, run.failed() > 0, o, note);
  if (o.json) {
    std::printf("%s", diffJson(run, o).c_str());
  } else {
    printTable(run.frames, o);
    printSummary(run, o);
    if (!note.empty()) std::printf("%s\n", note.c_str());
  }
  std::fflush(stdout);
  writeJunitFile(run, o);
  return run.failed() == 0 ? kExitOk : kExitFailed;
}

}  // namespace

int cmdDiffPaths(const DiffOptions& o, const DiffSheetOptions& sheet) {
  std::error_code ec;
  const bool dirA = fs::is_directory(o.a, ec), dirB = fs::is_directory(o.b, ec);
  if (dirA && dirB) return diffDirs(o, sheet);
  if (dirA || dirB) {
    const std::string& other = dirA ? o.b : o.a;
    const std::string& dir = dirA ? o.a : o.b;
    if (!fs::exists(other, ec))
      throw InputError("diff: no such folder: '" + other + "' (the other argument, '" + dir +
                       "', is a folder)");
    throw InputError("diff: '" + dir + "' is a folder but '" + other +
                     "' is not: give two PNG files or two folders of frame_*.png");
  }
  if (!sheet.path.empty() || sheet.rowsGiven)
    throw InputError("diff: --sheet and --sheet-rows apply to two folders of frames");
  return cmdDiff(o);
}

}  // namespace partsim
