// cmd_assemble.cpp — `partsim assemble DIR [-o OUT.mp4] [--scene SCENE] [--fps N]`: encodes
// DIR/frame_00000.png, frame_00001.png, ... (contiguous from 0) into an MP4 with the video
// sink of `render` (io/video_sink.h), so the PNGs of a render assemble into the same file.
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <set>

#include "app/cache_commands.h"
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

}  // namespace

int cmdAssemble(const AssembleOptions& o) {
  Stopwatch wall;
  installInterruptHandlers();
  std::error_code ec;
  if (!fs::is_directory(o.dir, ec)) throw InputError(o.dir + ": no such folder");
  if (o.duration > 0 && o.scene.empty()) throw InputError("--duration: needs --scene");

  std::string name = fs::path(o.dir).lexically_normal().filename().string();
  if (name.empty() || name == ".")
    name = fs::path(o.dir).lexically_normal().parent_path().filename().string();
  int fps = 30, expected = -1;
  VideoOptions video;
  if (!o.scene.empty()) {
    Overrides ov;
    if (o.fps > 0) ov.fps = o.fps;
    if (o.duration > 0) ov.duration = o.duration;
    const SceneSpec spec = loadScene(o.scene, ov);
    name = spec.name;
    fps = spec.fps;
    video = VideoOptions{spec.video.crf, spec.video.preset};
    expected = spec.frameCount();
  }
  if (o.fps > 0) fps = o.fps;
  if (o.crf >= 0) video.crf = o.crf;
  if (!o.preset.empty()) video.preset = o.preset;
  const std::string out = o.out.empty() ? (fs::path(o.dir) / (name + ".mp4")).string() : o.out;

  std::set<int> found;
  for (const auto& e : fs::directory_iterator(o.dir, ec)) {
    const int k = frameNumber(e.path().filename().string());
    if (k >= 0 && e.is_regular_file(ec)) found.insert(k);
  }
  if (found.empty()) throw InputError(o.dir + ": no frame_*.png to assemble");
  // Contiguous from 0 (and, with --scene, up to the scene's last frame).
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

  const int frames = want;
  const std::string first = (fs::path(o.dir) / PngSink::frameName(0)).string();
  Image image = readPng(first);
  const int width = image.width, height = image.height;
  VideoSink sink(out, width, height, fps, video);
  Progress progress(frames, o.quiet);
  double decodeSeconds = 0;
  for (int k = 0; k < frames; ++k) {
    if (interrupted()) {
      progress.finish();
      std::fprintf(stderr, "partsim: interrupted at frame %d/%d; nothing written\n", k, frames);
      return 128 + interruptSignal();
    }
    const std::string path = (fs::path(o.dir) / PngSink::frameName(k)).string();
    if (k > 0) {
      Stopwatch sw;
      image = readPng(path);
      decodeSeconds += sw.seconds();
    }
    if (image.width != width || image.height != height)
      throw InputError(path + ": " + std::to_string(image.width) + "x" +
                       std::to_string(image.height) + ", the first frame is " +
                       std::to_string(width) + "x" + std::to_string(height));
    sink.push(image);
    progress.update(k + 1);
  }
  sink.finish();
  progress.finish();
  const double w = wall.seconds();
  std::printf("partsim assemble: %s, %d frames at %dx%d, %d fps in %.2f s (%.1f frames/s)\n",
              o.dir.c_str(), frames, width, height, fps, w, w > 0 ? frames / w : 0.0);
  std::printf("  %-10s %8.3f s   PNG read on the main thread\n", "decode", decodeSeconds);
  std::printf("  %-10s %8.3f s   libx264 %s CRF %d on its own thread, overlapped\n", "encode",
              sink.encodeSeconds(), video.preset.c_str(), video.crf);
  std::printf("  wrote      %s\n", out.c_str());
  return kExitOk;
}

}  // namespace partsim
