// cmd_assemble.cpp — `partsim assemble DIR [-o OUT.mp4] [--cache CACHE | --scene SCENE]
// [--fps N]`: encodes DIR/frame_00000.png, frame_00001.png, ... (contiguous from 0) into an MP4
// with the video sink of `render` (io/video_sink.h), so the PNGs of a render assemble into the
// same file. Stages: plan (name, rate, encoder settings and frame count from the cache's
// manifest, the scene or the defaults) -> count the frames (every missing range named) ->
// frame loop (read PNG -> encode) -> summary.
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <set>

#include "app/cache_commands.h"
#include "app/frame_loop.h"
#include "app/interrupt.h"
#include "app/progress.h"
#include "app/run_outputs.h"
#include "app/shard.h"
#include "app/video_fit.h"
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
// the cache (--cache) or the scene (--scene), and the frame count and size they expect (-1
// and 0 without one); `from` names where the frame count came from, for messages.
struct AssemblePlan {
  std::string name, out, from;
  int fps = 30, expected = -1;
  int width = 0, height = 0;
  VideoOptions video;
  std::uint64_t maxBytes = 0;  // [video] max_size / --max-size (0: none)
};

// --cache: everything from the manifest; --fps, --duration and --scene must agree with it.
void planFromCache(const AssembleOptions& o, AssemblePlan& p) {
  const FrameCacheReader cache(o.cache, "--cache");
  const CacheManifest& m = cache.manifest();
  auto agrees = [&](const char* flag, const std::string& given, const std::string& recorded) {
    checkFlagAgrees(cache, flag, given, recorded, "assemble --cache");
  };
  if (o.fps > 0) agrees("--fps", std::to_string(o.fps), std::to_string(m.fps));
  if (o.duration > 0) agrees("--duration", shortestText(o.duration), shortestText(m.duration));
  if (!o.scene.empty()) {
    const std::string hash = sceneFileHash(o.scene);
    if (hash != m.sceneHash)
      agrees("--scene", o.scene + " (content hash " + hash + ")",
             m.sceneFile + " (content hash " + m.sceneHash + ")");
  }
  if (m.videoCrf < 0 || m.videoPreset.empty())
    throw InputError((fs::path(cache.dir()) / "manifest").string() +
                     ": records no [video] settings (made by an earlier partsim); re-run "
                     "partsim simulate --cache, or give --scene instead of --cache");
  p.name = m.scene;
  p.fps = m.fps;
  p.video.crf = m.videoCrf;
  p.video.preset = m.videoPreset;
  p.video.chroma444 = m.videoChroma444;
  p.maxBytes = m.videoMaxBytes;
  p.expected = m.frames;
  p.width = m.width;
  p.height = m.height;
  p.from = "the frame cache " + cache.dir();
}

AssemblePlan planAssemble(const AssembleOptions& o) {
  AssemblePlan p;
  p.name = fs::path(o.dir).lexically_normal().filename().string();
  if (p.name.empty() || p.name == ".")
    p.name = fs::path(o.dir).lexically_normal().parent_path().filename().string();
  if (!o.cache.empty()) {
    planFromCache(o, p);
  } else if (!o.scene.empty()) {
    Overrides ov;
    if (o.fps > 0) ov.fps = o.fps;
    if (o.duration > 0) ov.duration = o.duration;
    const SceneSpec spec = loadScene(o.scene, ov);
    p.name = spec.name;
    p.fps = spec.fps;
    p.video = videoOptionsOf(spec);
    p.maxBytes = spec.video.maxBytes;
    p.expected = spec.frameCount();
    p.from = o.scene;
  }
  if (o.fps > 0) p.fps = o.fps;
  if (o.crf >= 0) p.video.crf = o.crf;
  if (!o.preset.empty()) p.video.preset = o.preset;
  if (o.maxBytes > 0) p.maxBytes = o.maxBytes;
  p.out = o.out.empty() ? (fs::path(o.dir) / (p.name + ".mp4")).string() : o.out;
  return p;
}

std::set<int> framesIn(const std::string& dir) {
  std::error_code ec;
  std::set<int> found;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const int k = frameNumber(e.path().filename().string());
    if (k >= 0 && e.is_regular_file(ec)) found.insert(k);
  }
  return found;
}

// "frame_00007.png..frame_00014.png, frame_00030.png": the frames of 0..want-1 not in `found`.
std::string missingRanges(const std::set<int>& found, int want) {
  std::string text;
  for (int k = 0; k < want; ++k) {
    if (found.count(k)) continue;
    int last = k;
    while (last + 1 < want && !found.count(last + 1)) ++last;
    text += (text.empty() ? "" : ", ") + PngSink::frameName(k);
    if (last > k) text += ".." + PngSink::frameName(last);
    k = last;
  }
  return text;
}

// "; shards with missing frames (of 4): 1,3 (re-render them with --shard I/4)": the shards
// of `shards` (render --shard) whose range holds a frame of 0..want-1 not in `found`.
std::string missingShards(const std::set<int>& found, int want, int shards) {
  std::string list;
  for (int i = 0; i < shards; ++i) {
    const ShardFrames r = shardFrames(i, shards, want);
    bool complete = true;
    for (int k = r.first; k <= r.last && complete; ++k) complete = found.count(k) > 0;
    if (!complete) list += (list.empty() ? "" : ",") + std::to_string(i);
  }
  const std::string n = std::to_string(shards);
  return "; shards with missing frames (of " + n + "): " + list +
         " (re-render them with --shard I/" + n + ")";
}

// The frame count: frame_*.png in the folder must run from 0 without gaps (and, with --cache
// or --scene, end at its last frame); otherwise an InputError naming every missing range
// (and, with --shards N, the shards they belong to) or the frame beyond the last.
int countFrames(const AssembleOptions& o, const AssemblePlan& p) {
  const std::set<int> found = framesIn(o.dir);
  if (found.empty() && p.expected <= 0) throw InputError(o.dir + ": no frame_*.png to assemble");
  const int want = p.expected > 0 ? p.expected : *found.rbegin() + 1;
  const auto have = static_cast<int>(std::distance(found.begin(), found.lower_bound(want)));
  if (have < want)
    throw InputError(o.dir + ": " + std::to_string(want - have) + " of the " +
                     std::to_string(want) + " frames missing: " + missingRanges(found, want) +
                     " (assemble needs " + PngSink::frameName(0) + " to " +
                     PngSink::frameName(want - 1) + " without gaps" +
                     (p.from.empty() ? "" : ", as " + p.from + " says") + ")" +
                     (o.shards > 0 ? missingShards(found, want, o.shards) : ""));
  if (p.expected > 0 && *found.rbegin() >= p.expected)
    throw InputError((fs::path(o.dir) / PngSink::frameName(*found.rbegin())).string() +
                     ": beyond the last frame " + std::to_string(p.expected - 1) + " of " + p.from);
  return want;
}

// frame_00000.png, which must have the size the cache records (when it records one).
Image firstFrame(const std::string& dir, const AssemblePlan& plan) {
  const std::string path = (fs::path(dir) / PngSink::frameName(0)).string();
  Image image = readPng(path);
  if (plan.width > 0 && (image.width != plan.width || image.height != plan.height))
    throw InputError(path + ": " + std::to_string(image.width) + "x" +
                     std::to_string(image.height) + ", " + plan.from + " draws its frames at " +
                     std::to_string(plan.width) + "x" + std::to_string(plan.height));
  return image;
}

// The PNG frames as the frame loop's stages: read frame k (all of the first one's size),
// push it to the video sink.
class PngFrames final : public FrameStages {
 public:
  PngFrames(const std::string& dir, const AssemblePlan& plan)
      : dir_(dir),
        image_(firstFrame(dir, plan)),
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

// With a size limit: the MP4 as encoded if it fits, else encoded again at the lowest CRF that
// fits (app/video_fit.h).
SizeReport fitAssembled(const AssembleOptions& o, const AssemblePlan& plan, int frames) {
  if (plan.maxBytes == 0) return {};
  return fitIfLarger({.framesDir = o.dir,
                      .frames = frames,
                      .fps = plan.fps,
                      .path = plan.out,
                      .shownPath = plan.out,
                      .video = plan.video,
                      .maxBytes = plan.maxBytes,
                      .firstBytes = 0,
                      .quiet = o.quiet});
}

}  // namespace

int cmdAssemble(const AssembleOptions& o) {
  Stopwatch wall;
  installInterruptHandlers();
  std::error_code ec;
  if (!fs::is_directory(o.dir, ec)) throw InputError(o.dir + ": no such folder");
  if (o.duration > 0 && o.scene.empty() && o.cache.empty())
    throw InputError("--duration: needs --scene or --cache");
  const AssemblePlan plan = planAssemble(o);
  const int frames = countFrames(o, plan);
  if (o.check) {
    std::printf(
        "partsim assemble: %s: all %d frames present, %s\n", o.dir.c_str(), frames,
        plan.from.empty() ? "from frame_00000.png on" : ("as " + plan.from + " says").c_str());
    return kExitOk;
  }

  PngFrames run(o.dir, plan);
  Progress progress(frames, o.quiet);
  const int rc = runFrameLoop(
      {.first = 0, .last = frames - 1, .total = frames, .left = "nothing written"}, progress, run);
  if (rc != kExitOk) return rc;
  run.finish();
  progress.finish();
  const SizeReport size = fitAssembled(o, plan, frames);

  const double w = wall.seconds();
  std::printf("partsim assemble: %s, %d frames at %dx%d, %d fps in %.2f s (%.1f frames/s)\n",
              o.dir.c_str(), frames, run.width(), run.height(), plan.fps, w,
              w > 0 ? frames / w : 0.0);
  std::printf("  %-10s %8.3f s   PNG read on the main thread\n", "decode", run.decodeSeconds);
  std::printf("  %-10s %8.3f s   %s, on its own thread, overlapped\n", "encode",
              run.encodeSeconds(), videoSettingsText(run.videoOptions()).c_str());
  printSizeLine(stdout, size);
  std::printf("  wrote      %s\n", plan.out.c_str());
  return kExitOk;
}

}  // namespace partsim
