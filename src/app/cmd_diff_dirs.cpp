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

#include "app/review_commands.h"
#include "core/error.h"
#include "io/contact_sheet.h"
#include "io/image_diff.h"
#include "io/png.h"

namespace partsim {

namespace fs = std::filesystem;

namespace {

struct FrameResult {
  std::string name;
  bool inA = false, inB = false;
  bool compared = false;  // both read and of the same size: `m` is valid
  DiffMetrics m;
  bool pass = false;
  std::string note;  // why it failed without metrics
};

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
    r.note = std::string("missing from ") + (r.inA ? "B (" + o.b + ")" : "A (" + o.a + ")");
    return;
  }
  try {
    const Image a = readPng((fs::path(o.a) / r.name).string());
    const Image b = readPng((fs::path(o.b) / r.name).string());
    if (a.width != b.width || a.height != b.height) {
      r.note = "sizes differ: A is " + std::to_string(a.width) + "x" + std::to_string(a.height) +
               ", B is " + std::to_string(b.width) + "x" + std::to_string(b.height);
      return;
    }
    r.m = compareImages(a, b, o.threshold);
    r.compared = true;
    r.pass = withinThresholds(r.m, o);
  } catch (const std::exception& e) {
    r.note = e.what();
  }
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

void printTable(const std::vector<FrameResult>& results) {
  int w = static_cast<int>(std::string("frame").size());
  for (const auto& r : results) w = std::max(w, static_cast<int>(r.name.size()));
  std::printf("%-*s  %8s  %9s  %4s  %10s  %s\n", w, "frame", "psnr", "rmse", "max", "differing",
              "result");
  for (const auto& r : results) {
    if (r.compared)
      std::printf("%-*s  %8s  %9.3f  %4d  %10zu  %s\n", w, r.name.c_str(),
                  psnrText(r.m.psnr).c_str(), r.m.rmse, r.m.maxDiff, r.m.differing,
                  r.pass ? "pass" : "FAIL");
    else
      std::printf("%-*s  %8s  %9s  %4s  %10s  %s  %s\n", w, r.name.c_str(), "-", "-", "-", "-",
                  "FAIL", r.note.c_str());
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
    Image d = diffImage(a, b, o.threshold);
    cells.push_back(std::move(a));
    cells.push_back(std::move(b));
    cells.push_back(std::move(d));
    labels.push_back(r->name + "  A " + (r->pass ? "pass" : "FAIL"));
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
  for (const auto& n : inA) byName[n].inA = true;
  for (const auto& n : inB) byName[n].inB = true;
  std::vector<FrameResult> results;
  for (auto& [name, r] : byName) {
    r.name = name;
    results.push_back(r);
  }
  return results;
}

// The summary line and the failed frames; returns how many failed.
int printSummary(const std::vector<FrameResult>& results,
                 const std::vector<const FrameResult*>& compared, const DiffOptions& o) {
  int failed = 0, missing = 0;
  for (const auto& r : results) {
    if (!r.pass) ++failed;
    if (!r.inA || !r.inB) ++missing;
  }
  std::printf("summary: frames=%zu compared=%zu failed=%d missing=%d", results.size(),
              compared.size(), failed, missing);
  if (!compared.empty())
    std::printf(" worst=%s %s", compared.front()->name.c_str(),
                formatMetrics(compared.front()->m).c_str());
  else
    std::printf(" worst=none");
  std::printf(" threshold=%d result=%s\n", o.threshold, failed == 0 ? "pass" : "fail");
  if (failed > 0) {
    std::printf("failed:");
    for (const auto& r : results)
      if (!r.pass) std::printf(" %s", r.name.c_str());
    std::printf("\n");
  }
  return failed;
}

// The contact sheet of the sheet.rows worst frames (`compared` is worst first).
void writeWorstSheet(const std::string& sheetPath, const DiffSheetOptions& sheet,
                     const std::vector<const FrameResult*>& compared, const DiffOptions& o) {
  if (sheet.rows <= 0) return;
  if (compared.empty()) {
    std::printf("sheet: not written (no pair of frames could be compared)\n");
    return;
  }
  const std::vector<const FrameResult*> worst(
      compared.begin(),
      compared.begin() +
          std::min<std::ptrdiff_t>(sheet.rows, static_cast<std::ptrdiff_t>(compared.size())));
  std::fflush(stdout);
  const int rows = writeSheet(sheetPath, worst, o);
  std::printf("sheet: %s (%d worst frame%s: A | B | diff)\n", sheetPath.c_str(), rows,
              rows == 1 ? "" : "s");
}

// Stages: check the options -> list both folders -> compare every frame (in parallel) ->
// table -> summary -> sheet of the worst frames.
int diffDirs(const DiffOptions& o, const DiffSheetOptions& sheet) {
  const std::string sheetPath = checkSheetOptions(o, sheet);
  std::vector<FrameResult> results = frameUnion(o);
  compareAll(results, o);
  printTable(results);

  std::vector<const FrameResult*> compared;
  for (const auto& r : results)
    if (r.compared) compared.push_back(&r);
  std::sort(compared.begin(), compared.end(),
            [](const FrameResult* x, const FrameResult* y) { return worse(*x, *y); });
  const int failed = printSummary(results, compared, o);
  writeWorstSheet(sheetPath, sheet, compared, o);
  std::fflush(stdout);
  return failed == 0 ? kExitOk : kExitFailed;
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
