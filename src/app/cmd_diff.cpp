// cmd_diff.cpp — `partsim diff A.png B.png`: one line of key=value metrics (or --json, and
// --junit FILE); exit 0 when within the limits, 1 when not (two sizes fail too), 2 when a file
// cannot be read. (Two folders: cmd_diff_dirs.cpp; the limits and outputs: diff_report.h.)
#include <cstdio>

#include "app/commands.h"
#include "app/diff_report.h"
#include "app/review_commands.h"
#include "core/error.h"
#include "io/image_diff.h"
#include "io/png.h"

namespace partsim {

namespace {

// "psnr=… rmse=… max=… differing=… pixels=… [ssim=… ssim_low=…] threshold=… result=…
// [reason=…]", or for two sizes "psnr=nan rmse=nan max=nan differing=nan size_a=WxH size_b=WxH
// threshold=… result=fail reason=size" (the metric keys are always there, as CONTRACT.md says;
// nan: not comparable).
void printLine(const FrameResult& r, const Image& a, const Image& b, const DiffOptions& o) {
  if (r.compared) {
    std::printf("%s", formatMetrics(r.m).c_str());
    if (r.ssim) std::printf(" ssim=%.4f ssim_low=%.4f", r.ssim->mean, r.ssim->low);
  } else {
    std::printf("psnr=nan rmse=nan max=nan differing=nan size_a=%dx%d size_b=%dx%d", a.width,
                a.height, b.width, b.height);
  }
  std::printf(" threshold=%d result=%s", o.threshold, r.pass() ? "pass" : "fail");
  if (!r.pass()) std::printf(" reason=%s", r.limitList().c_str());
  std::printf("\n");
}

}  // namespace

int cmdDiff(const DiffOptions& o) {
  checkJunitPath(o);
  const Image a = readPng(o.a);
  const Image b = readPng(o.b);
  DiffRun run;
  run.mode = "images";
  run.frames.resize(1);
  FrameResult& r = run.frames.front();
  r.name = o.b;
  evaluatePair(r, a, b, o);
  if (r.compared) run.worst = &r;
  if (!o.diffOut.empty() && r.compared)
    writePng(o.diffOut, diffImage(a, b, DiffRule{o.threshold, o.aaTolerant}));
  if (o.json)
    std::printf("%s", diffJson(run, o).c_str());
  else if (!o.failuresOnly || !r.pass())
    printLine(r, a, b, o);
  std::fflush(stdout);
  writeJunitFile(run, o);
  return r.pass() ? kExitOk : kExitFailed;
}

}  // namespace partsim
