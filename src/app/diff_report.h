// diff_report.h — one frame's result in `partsim diff` (both forms): its metrics, the limits
// it broke (each failure names its limit), and the machine-readable outputs, JSON (--json) and
// JUnit XML (--junit FILE). The keys are documented in docs/diff-output.md; keep them stable.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "app/commands.h"
#include "io/image_diff.h"
#include "io/image_ssim.h"

namespace partsim {

// Why a frame failed. `limit` is one of: "differing" (more differing pixels than
// --max-differing), "psnr" (below --min-psnr), "ssim" (below --min-ssim), "size" (the two
// images differ in size), "missing" (in one folder only), "unreadable" (not a PNG).
struct DiffFailure {
  std::string limit;
  std::string message;  // e.g. "differing 50 > 0"
};

struct FrameResult {
  std::string name;  // the frame's file name (folders) or B's path (two images)
  bool inA = true, inB = true;
  bool compared = false;  // both read and of the same size: `m` is valid
  DiffMetrics m;
  std::optional<SsimStats> ssim;  // computed when --min-ssim is given
  std::vector<DiffFailure> failures;
  bool pass() const { return failures.empty(); }
  std::string reasonText() const;  // the messages joined by "; "
  std::string limitList() const;   // the limits joined by "," (e.g. "differing,psnr")
};

// Compares A and B (same size or a "size" failure) and records which limits they break.
void evaluatePair(FrameResult& r, const Image& a, const Image& b, const DiffOptions& o);

// The whole comparison: every frame, and the worst compared one (lowest PSNR, then most
// differing pixels; nullptr when none could be compared).
struct DiffRun {
  std::string mode;  // "images" or "folders"
  std::vector<FrameResult> frames;
  const FrameResult* worst = nullptr;
  std::string sheet;  // the contact sheet written, "" when none
  std::size_t failed() const;
  std::size_t missing() const;
  std::size_t compared() const;
};

// The JSON document of --json (docs/diff-output.md); with o.failuresOnly, "frames" lists the
// failing frames only (the summary still counts them all).
std::string diffJson(const DiffRun& run, const DiffOptions& o);

// JUnit XML: one <testsuite>, one <testcase> per frame (always all of them), a <failure> with
// the limits broken.
std::string diffJunit(const DiffRun& run, const DiffOptions& o);

// Writes the JUnit file of o.junit (when given). Throws RunError when it cannot be written.
void writeJunitFile(const DiffRun& run, const DiffOptions& o);

// Throws InputError when o.junit names a file in a folder that does not exist (checked before
// any image is read).
void checkJunitPath(const DiffOptions& o);

// `text` as a JSON string literal: quotes, backslashes and control characters escaped, bytes
// that are not valid UTF-8 replaced by U+FFFD.
std::string jsonString(std::string_view text);

// `text` escaped for XML 1.0 text and attribute values: & < > " ' as entities (htmlEscape),
// characters XML cannot hold (control characters other than tab, LF, CR) and invalid UTF-8 as
// U+FFFD.
std::string xmlEscape(std::string_view text);

}  // namespace partsim
