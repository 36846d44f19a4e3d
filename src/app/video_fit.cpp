#include "app/video_fit.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include "app/interrupt.h"
#include "core/error.h"
#include "core/stopwatch.h"
#include "io/png.h"
#include "io/png_sink.h"

namespace partsim {

namespace fs = std::filesystem;

namespace {

constexpr int kMaxCrf = 51;  // x264's lowest quality

// The next CRF to try after `crf` gave `bytes` over `limit`: x264 halves the size about
// every 6 CRF steps, so 6 log2(bytes / limit) steps up, at least one, at most to 51.
int nextCrf(int crf, std::uint64_t bytes, std::uint64_t limit) {
  const double steps =
      std::ceil(6.0 * std::log2(static_cast<double>(bytes) / static_cast<double>(limit)));
  return std::min(kMaxCrf, crf + std::max(1, static_cast<int>(steps)));
}

// The candidate files of one search, each at its CRF; the destructor removes all but the one
// kept (Ctrl-C, an error: none is kept).
class Candidates {
 public:
  explicit Candidates(std::string path) : path_(std::move(path)) {}
  ~Candidates() {
    std::error_code ec;
    for (const auto& [crf, file] : files_)
      if (crf != kept_) fs::remove(file, ec);
  }
  Candidates(const Candidates&) = delete;
  Candidates& operator=(const Candidates&) = delete;

  std::string add(int crf) {
    return files_[crf] = path_ + ".crf" + std::to_string(crf) + ".partsim-fit.mp4";
  }
  void drop(int crf) {
    std::error_code ec;
    fs::remove(files_.at(crf), ec);
    files_.erase(crf);
  }
  // Moves the candidate at `crf` to the final path.
  void keep(int crf) {
    fs::rename(files_.at(crf), path_);
    kept_ = crf;
  }

 private:
  std::string path_;
  std::map<int, std::string> files_;
  int kept_ = -1;
};

// Encodes the PNG frames into `path` at `crf`; returns the file's size.
std::uint64_t encodeAt(const FitRequest& req, int crf, const std::string& path) {
  VideoOptions options = req.video;
  options.crf = crf;
  std::unique_ptr<VideoSink> sink;
  for (int k = 0; k < req.frames; ++k) {
    if (interrupted())
      throw InterruptedError("interrupted while fitting the MP4 under the size limit",
                             interruptSignal());
    const Image image = readPng((fs::path(req.framesDir) / PngSink::frameName(k)).string());
    if (!sink)
      sink = std::make_unique<VideoSink>(path, image.width, image.height, req.fps, options);
    sink->push(image);
  }
  sink->finish();
  return fs::file_size(path);
}

void report(const FitRequest& req, int crf, std::uint64_t bytes) {
  if (req.quiet || !::isatty(2)) return;
  std::fprintf(stderr, "  fit: CRF %d -> %s (limit %s)\n", crf, decimalBytes(bytes).c_str(),
               decimalBytes(req.maxBytes).c_str());
}

}  // namespace

std::string decimalBytes(std::uint64_t bytes) {
  char text[32];
  const double b = static_cast<double>(bytes);
  if (b >= 1e9)
    std::snprintf(text, sizeof text, "%.2f GB", b / 1e9);
  else if (b >= 1e6)
    std::snprintf(text, sizeof text, "%.2f MB", b / 1e6);
  else if (b >= 1e3)
    std::snprintf(text, sizeof text, "%.1f kB", b / 1e3);
  else
    std::snprintf(text, sizeof text, "%llu B", static_cast<unsigned long long>(bytes));
  return text;
}

FitResult fitVideo(const FitRequest& req) {
  Stopwatch clock;
  FitResult result;
  Candidates candidates(req.path);
  // Step 1: CRFs upwards until one fits. `tooBig` is the largest CRF known not to fit.
  int tooBig = req.video.crf, crf = req.video.crf;
  std::uint64_t bytes = req.firstBytes;
  if (bytes == 0) {
    bytes = encodeAt(req, crf, candidates.add(crf));
    ++result.encodes;
    report(req, crf, bytes);
    if (bytes <= req.maxBytes) {
      candidates.keep(crf);
      return {crf, bytes, result.encodes, clock.seconds()};
    }
    candidates.drop(crf);
  }
  int fits = -1;
  std::uint64_t fitsBytes = 0;
  while (fits < 0) {
    if (crf == kMaxCrf)
      throw RunError(req.path + ": does not fit in " + decimalBytes(req.maxBytes) +
                     ": at CRF 51, the lowest quality, it is " + decimalBytes(bytes) +
                     " (make the frames smaller, fewer or shorter)");
    tooBig = crf;
    crf = nextCrf(crf, bytes, req.maxBytes);
    bytes = encodeAt(req, crf, candidates.add(crf));
    ++result.encodes;
    report(req, crf, bytes);
    if (bytes <= req.maxBytes) {
      fits = crf;
      fitsBytes = bytes;
    } else {
      candidates.drop(crf);
    }
  }
  // Step 2: bisection between tooBig (does not fit) and fits (fits) for the lowest that fits.
  while (fits - tooBig > 1) {
    const int mid = tooBig + (fits - tooBig) / 2;
    bytes = encodeAt(req, mid, candidates.add(mid));
    ++result.encodes;
    report(req, mid, bytes);
    if (bytes <= req.maxBytes) {
      candidates.drop(fits);
      fits = mid;
      fitsBytes = bytes;
    } else {
      candidates.drop(mid);
      tooBig = mid;
    }
  }
  candidates.keep(fits);
  return {fits, fitsBytes, result.encodes, clock.seconds()};
}

}  // namespace partsim

namespace partsim {

SizeReport fitIfLarger(FitRequest req) {
  SizeReport r{.limit = req.maxBytes,
               .bytes = fs::file_size(req.path),
               .crf = req.video.crf,
               .askedCrf = req.video.crf};
  if (r.bytes <= r.limit) return r;
  req.firstBytes = r.bytes;
  const FitResult fit = fitVideo(req);
  r.bytes = fit.bytes;
  r.crf = fit.crf;
  r.encodes = fit.encodes;
  r.seconds = fit.seconds;
  return r;
}

}  // namespace partsim
