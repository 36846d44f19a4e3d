// video_fit.h — an MP4 that fits a size limit (`--max-size`, `[video] max_size`) at the best
// quality that fits: the lowest x264 CRF, no lower than the one asked for, whose file is at
// most the limit, found by encoding the frames again (from their PNGs) at other CRFs.
//
// How: the MP4 at the asked-for CRF c0 is s0 bytes. x264's size falls by about half for
// every 6 CRF steps, so the next CRF tried is c + ceil(6 log2(s / limit)) (at least c + 1)
// until one fits; then a bisection between the largest CRF that did not fit and the smallest
// that did finds the lowest fitting CRF. Only measured sizes decide, so the result is always
// at most the limit; the search assumes that a higher CRF never makes the file larger (true
// of x264 in practice, not a theorem: a non-monotone step can only make it stop at a CRF one
// or two above the best). Typically 2–4 encodes. Deterministic: the same frames and settings
// give the same CRF and bytes (the encoder's threads are fixed, video_sink.h).
// Limits: CRF 51 is the floor of quality; a clip that does not fit even there is a RunError
// (exit 1) naming the size it reached, and nothing is written.
#pragma once

#include <cstdint>
#include <string>

#include "io/video_sink.h"

namespace partsim {

struct FitRequest {
  std::string framesDir;  // frame_00000.png .. frame_<frames-1>.png
  int frames = 0, fps = 30;
  std::string path;       // the MP4 to write (replaced)
  std::string shownPath;  // its name in messages ("": path), e.g. the published one
  VideoOptions video;     // its crf is the best quality wanted
  std::uint64_t maxBytes = 0;
  std::uint64_t firstBytes = 0;  // > 0: the size of `path` already encoded at video.crf
  bool quiet = false;            // no progress lines on stderr
};

struct FitResult {
  int crf = 0;              // the CRF of the file written
  std::uint64_t bytes = 0;  // its size
  int encodes = 0;          // how many encodes the search took (not counting firstBytes)
  double seconds = 0.0;     // the search's wall time
};

// Writes req.path at the lowest CRF >= req.video.crf whose size is at most req.maxBytes.
FitResult fitVideo(const FitRequest& req);

// What a size limit did to an MP4, for the summary's "size" line.
struct SizeReport {
  std::uint64_t limit = 0, bytes = 0;  // limit 0: no limit was set
  int crf = 0, askedCrf = 0, encodes = 0;
  double seconds = 0.0;
};
// req.path as encoded at req.video.crf if it is at most req.maxBytes, else fitVideo().
SizeReport fitIfLarger(FitRequest req);

// "5.00 MB": decimal units, as the limit is written.
std::string decimalBytes(std::uint64_t bytes);

}  // namespace partsim
