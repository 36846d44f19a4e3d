// commands.h — one function per subcommand (each in its own file), called by main.
#pragma once

#include <optional>
#include <string>

#include "app/pipeline.h"

namespace partsim {

// `force`: print the memory estimate but do not refuse the scene for it (--force).
int cmdCheck(const std::string& scenePath, const Overrides& o, bool force);

struct DiffOptions {
  std::string a, b, diffOut;
  int threshold = 2;          // channel difference above which a pixel "differs"
  bool aaTolerant = false;    // --aa: the anti-aliasing tolerant rule (io/image_diff.h)
  double maxDiffering = 0.0;  // allowed differing pixels: a count, or a percentage if percent
  bool percent = false;
  bool maxDifferingGiven = false;  // with --min-ssim, the count is checked only when given
  double minPsnr = 0.0;            // 0 = not checked
  std::optional<double> minSsim;   // --min-ssim: SSIM at ssimPercentile must reach it
  double ssimPercentile = 1.0;     // --ssim-percentile, 0..100
  bool json = false;               // --json: one JSON document on stdout instead of text
  bool failuresOnly = false;       // --failures-only: list failing frames only (stdout)
  std::string junit;               // --junit FILE: JUnit XML, one testcase per frame
};
int cmdDiff(const DiffOptions& o);

}  // namespace partsim
