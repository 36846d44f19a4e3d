// cmd_diff.cpp — `partsim diff A.png B.png`: one line of key=value metrics; exit 0 when
// within the thresholds, 1 when not. (Two folders: cmd_diff_dirs.cpp.)
#include <cstdio>

#include "app/commands.h"
#include "app/review_commands.h"
#include "core/error.h"
#include "io/image_diff.h"
#include "io/png.h"

namespace partsim {

bool withinThresholds(const DiffMetrics& m, const DiffOptions& o) {
  const double allowed =
      o.percent ? o.maxDiffering / 100.0 * static_cast<double>(m.pixels) : o.maxDiffering;
  return static_cast<double>(m.differing) <= allowed && m.psnr >= o.minPsnr;
}

int cmdDiff(const DiffOptions& o) {
  const Image a = readPng(o.a);
  const Image b = readPng(o.b);
  if (a.width != b.width || a.height != b.height)
    throw InputError("diff: sizes differ: " + o.a + " is " + std::to_string(a.width) + "x" +
                     std::to_string(a.height) + ", " + o.b + " is " + std::to_string(b.width) +
                     "x" + std::to_string(b.height));
  const DiffMetrics m = compareImages(a, b, o.threshold);
  const bool pass = withinThresholds(m, o);
  std::printf("%s threshold=%d result=%s\n", formatMetrics(m).c_str(), o.threshold,
              pass ? "pass" : "fail");
  if (!o.diffOut.empty()) writePng(o.diffOut, diffImage(a, b, o.threshold));
  return pass ? kExitOk : kExitFailed;
}

}  // namespace partsim
