// cmd_assemble.cpp — `partsim assemble DIR [-o OUT.mp4] [--scene SCENE] [--fps N]`: encodes
// DIR/frame_00000.png, frame_00001.png, ... (contiguous from 0) into an MP4 with the video
// sink of `render` (io/video_sink.h), so the PNGs of a render assemble into the same file.
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <set>

#include "app/cache_commands.h"
#include "app/frame_loop.h"
#include "app/interrupt.h"
#include "app/progress.h"
#include "core/error.h"
#include "core/stopwatch.h"
#include "io/png.h"
#include "io/png_sink.h"
#include "io/video_sink.h"

namespace partsim {

namespace fs = std::filesystem;

namespace {

// frame_<digits>.png -> the number; -1 for any other name.
int frameNumber(const std::string& name) {
  const std::string pre = "frame_", post = ".png";
  if (name.size() <= pre.size() + post.size() || name.rfind(pre, 0) != 0 ||
      name.compare(name.size() - post.size(), post.size(), post) != 0)
    return -1;
  const std::string digits = name.substr(pre.size(), name.size() - pre.size() - post.size());
  if (digits.size() > 9 ||
      !std::all_of(digits.begin(), digits.end(), [](unsigned char c) { return std::isdigit(c); }))
    return -1;
  return std::stoi(digits);
}

// What the MP4 is made of: its name, path, rate and encoder settings, from the options and
// the scene (--scene), and the frame count the scene expects (-1 without one).
struct AssemblePlan {
  std::string name, out;
  int fps = 30, expected = -1;
  VideoOptions video;
};

AssemblePlan planAssemble(const AssembleOptions& o) {
  AssemblePlan p;
  p.name = fs::path(o.dir).lexically_normal().filename().string();
  if (p.name.empty() || p.name == ".")
    p.name = fs::path(o.dir).lexically_normal().parent_path().filename().string();
  if (!o.scene.empty()) {
    Overrides ov;
    if (o.fps > 0) ov.fps = o.fps;
    if (o.duration > 0) ov.duration = o.duration;
    const SceneSpec spec = loadScene(o.scene, ov);
    p.name = spec.name;
    p.fps = spec.fps;
    p.video = VideoOptions{spec.video.crf, spec.video.preset};
    p.expected = spec.frameCount();
  }
  if (o.fps > 0) p.fps = o.fps;
  if (o.crf >= 0) p.video.crf = o.crf;
  if (!o.preset.empty()) p.video.preset = o.preset;
  p.out = o.out.empty() ? (fs::path(o.dir) / (p.name + ".mp4")).string() : o.out;
  return p;
}

// The frame count: frame_*.png in the folder must run from 0 without gaps (and, with
// --scene, end at the scene's last frame); InputError naming the first that breaks it.
int countFrames(const AssembleOptions& o, int expected) {
  std::error_code ec;
  std::set<int> found;
  for (const auto& e : fs::directory_iterator(o.dir, ec)) {
    const int k = frameNumber(e.path().filename().string());
    if (k >= 0 && e.is_regular_file(ec)) found.insert(k);
  }
  if (found.empty()) throw InputError(o.dir + ": no frame_*.png to assemble");
  const int want = expected > 0 ? expected : *found.rbegin() + 1;
  int missing = -1;
  for (int k = 0; k < want && missing < 0; ++k)
    if (!found.count(k)) missing = k;
  if (missing >= 0)
    throw InputError((fs::path(o.dir) / PngSink::frameName(missing)).string() +
                     ": missing (assemble needs " + PngSink::frameName(0) + " to " +
                     PngSink::frameName(want - 1) + " without gaps; " +
                     std::to_string(found.size()) + " frames found)");
  if (expected > 0 && *found.rbegin() >= expected)
    throw InputError((fs::path(o.dir) / PngSink::frameName(*found.rbegin())).string() +
                     ": beyond the scene's last frame " + std::to_string(expected - 1) + " (" +
                     o.scene + ")");
  return want;
}

// The PNG frames as the frame loop's stages: read frame k (all of the first one's size),
// push it to the video sink.
class PngFrames final : public FrameStages {
 public:
  PngFrames(const std::string& dir, const AssemblePlan& plan)
      : dir_(dir),
        image_(readPng((fs::path(dir) / PngSink::frameName(0)).string())),
        width_(image_.width),
        height_(image_.height),
        sink_(plan.out, width_, height_, plan.fps, plan.video) {}

  void advance(int k) override {
    const std::string path = (fs::path(dir_) / PngSink::frameName(k)).string();
    if (k > 0) {  // frame 0 was read for the size
      Stopwatch sw;
      image_ = readPng(path);
      decodeSeconds += sw.seconds();
    }
    if (image_.width != width_ || image_.height != height_)
      throw InputError(path + ": " + std::to_string(image_.width) + "x" +
                       std::to_string(image_.height) + ", the first frame is " +
                       std::to_string(width_) + "x" + std::to_string(height_));
  }
  void write(int) override { sink_.push(image_); }
  void finish() { sink_.finish(); }

  int width() const { return width_; }
  int height() const { return height_; }
  double encodeSeconds() const { return sink_.encodeSeconds(); }
  const VideoOptions& videoOptions() const { return sink_.options(); }
  double decodeSeconds = 0;

 private:
  std::string dir_;
  Image image_;
  const int width_, height_;
  VideoSink sink_;
};

}  // namespace

int cmdAssemble(const AssembleOptions& o) {
  Stopwatch wall;
  installInterruptHandlers();
  std::error_code ec;
  if (!fs::is_directory(o.dir, ec)) throw InputError(o.dir + ": no such folder");
  if (o.duration > 0 && o.scene.empty()) throw InputError("--duration: needs --scene");
  const AssemblePlan plan = planAssemble(o);
  const int frames = countFrames(o, plan.expected);

  PngFrames run(o.dir, plan);
  Progress progress(frames, o.quiet);
  const int rc = runFrameLoop(
      {.first = 0, .last = frames - 1, .total = frames, .left = "nothing written"}, progress, run);
  if (rc != kExitOk) return rc;
  run.finish();
  progress.finish();

  const double w = wall.seconds();
  std::printf("partsim assemble: %s, %d frames at %dx%d, %d fps in %.2f s (%.1f frames/s)\n",
              o.dir.c_str(), frames, run.width(), run.height(), plan.fps, w,
              w > 0 ? frames / w : 0.0);
  std::printf("  %-10s %8.3f s   PNG read on the main thread\n", "decode", run.decodeSeconds);
  std::printf("  %-10s %8.3f s   %s, on its own thread, overlapped\n", "encode",
              run.encodeSeconds(), videoSettingsText(run.videoOptions()).c_str());
  std::printf("  wrote      %s\n", plan.out.c_str());
  return kExitOk;
}

}  // namespace partsim
