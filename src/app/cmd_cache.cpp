// cmd_cache.cpp — the frame cache on the app side: its manifest and key from a scene, the
// trace rows of a moment, frame ranges and the summary texts. `partsim render SCENE
// --from-cache DIR` itself is render_from_cache.cpp.
#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "app/cache_commands.h"
#include "app/interrupt.h"
#include "app/pipeline.h"
#include "app/progress.h"
#include "core/error.h"
#include "core/stopwatch.h"
#include "core/version.h"
#include "io/png_sink.h"
#include "io/staging_dir.h"
#include "io/trace.h"
#include "io/video_sink.h"
#include "render/renderer.h"

namespace partsim {

namespace fs = std::filesystem;

namespace {

std::string hexDouble(double d) {
  char b[64];
  std::snprintf(b, sizeof b, "%a", d);
  return b;
}

template <class T>
std::string num(T d) {  // the shortest text that reads back as d
  char b[64];
  const auto r = std::to_chars(b, b + sizeof b, d);
  return std::string(b, r.ptr);
}

std::string vec3(const Vec3f& v) { return num(v[0]) + "," + num(v[1]) + "," + num(v[2]); }

std::string cameraText(const CameraSpec& c) {
  return "eye=" + vec3(c.eye) + " target=" + vec3(c.target) + " up=" + vec3(c.up) +
         " fov=" + num(c.fovDeg);
}

// The [render] keys of the look (core/view.h RenderSpec) as the manifest records them.
std::string lookText(const RenderSpec& r) {
  return std::string("drop_shadows=") + (r.dropShadows ? "1" : "0") +
         " drop_lines=" + (r.dropLines ? "1" : "0") +
         " drop_line_min_height=" + num(r.dropLineMinHeight) +
         " min_splat=" + (r.minSplat ? "1" : "0") + " motion_blur=" + std::to_string(r.motionBlur);
}

std::string sizeText(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

}  // namespace

std::string shortestText(double d) { return num(d); }

std::string sceneFileHash(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot read the scene file (" + std::strerror(errno) + ")");
  std::ostringstream text;
  text << in.rdbuf();
  const std::string bytes = text.str();
  return hex64(hash64(bytes.data(), bytes.size()));
}

CacheManifest cacheManifestFor(const SceneSpec& spec) {
  CacheManifest m;
  m.partsimVersion = PARTSIM_VERSION;
  m.scene = spec.name;
  std::error_code ec;
  const fs::path absolute = fs::absolute(spec.path, ec);
  m.sceneFile = (ec ? fs::path(spec.path) : absolute).lexically_normal().string();
  m.sceneHash = sceneFileHash(spec.path);
  m.fps = spec.fps;
  m.duration = spec.duration;
  m.dt = spec.dt;
  m.integrator = spec.integrator;
  m.seed = spec.seed;
  m.frames = spec.frameCount();
  m.prerollFrames = spec.prerollFrames();  // fixed by the scene file and fps, both in the key
  m.width = spec.render.width;
  m.height = spec.render.height;
  m.camera = cameraText(spec.camera);
  m.look = lookText(spec.render);
  m.videoCrf = spec.video.crf;
  m.videoPreset = spec.video.preset;
  m.videoChroma444 = spec.video.chroma444;
  m.videoMaxBytes = spec.video.maxBytes;
  m.overlayFlags = spec.overlayFlags.toPairs();
  // Everything the simulated states depend on: the whole scene file (conservative: a change
  // of a render-only key also asks for a new cache) and the overridable settings. --size is
  // not in it: frames do not depend on the picture size.
  const std::string keyText = "partsim-frame-cache-key 1\nscene_hash " + m.sceneHash + "\nfps " +
                              std::to_string(m.fps) + "\nduration " + hexDouble(m.duration) +
                              "\ndt " + hexDouble(m.dt) + "\nintegrator " + m.integrator +
                              "\nseed " + std::to_string(m.seed) + "\n";
  m.key = hash64(keyText.data(), keyText.size());
  if (m.key == 0) m.key = 1;  // 0 means "not checked" to decodeFrame
  return m;
}

std::unique_ptr<FrameCacheWriter> openCacheWriter(const SceneSpec& spec, const std::string& dir) {
  return std::make_unique<FrameCacheWriter>(dir, cacheManifestFor(spec));
}

void checkCacheMatches(const FrameCacheReader& cache, const SceneSpec& spec) {
  const CacheManifest& have = cache.manifest();
  const CacheManifest want = cacheManifestFor(spec);
  const std::string where = (fs::path(cache.dir()) / "manifest").string() + ": ";
  const std::string redo = " (re-run: partsim simulate " + spec.path + " --cache " + cache.dir() +
                           " with the same flags)";
  auto differs = [&](const std::string& what, const std::string& a, const std::string& b) {
    if (a != b)
      throw InputError(where + "the cache was made with " + what + " " + a + ", this run has " + b +
                       redo);
  };
  if (have.sceneHash != want.sceneHash)
    throw InputError(where + "the cache was made from a different scene file (\"" + have.scene +
                     "\" from " + have.sceneFile + ", content hash " + have.sceneHash + "; " +
                     spec.path + " hashes to " + want.sceneHash + ")" + redo);
  differs("--fps", std::to_string(have.fps), std::to_string(want.fps));
  differs("--duration", num(have.duration), num(want.duration));
  differs("--dt", num(have.dt), num(want.dt));
  differs("--integrator", have.integrator, want.integrator);
  differs("--seed", std::to_string(have.seed), std::to_string(want.seed));
  differs("preroll_frames", std::to_string(have.prerollFrames), std::to_string(want.prerollFrames));
  if (have.key != want.key || have.frames != want.frames)
    throw InputError(where + "the cache key " + hex64(have.key) + " does not match this run's " +
                     hex64(want.key) + redo);
}

void checkFlagAgrees(const FrameCacheReader& cache, const std::string& flag,
                     const std::string& given, const std::string& recorded,
                     const std::string& command) {
  if (given == recorded) return;
  throw InputError(flag + " " + given + " contradicts the frame cache " + cache.dir() +
                   ", made with " + flag + " " + recorded + " (" +
                   (fs::path(cache.dir()) / "manifest").string() + "); leave " + flag +
                   " out: " + command + " takes it from the cache");
}

SceneSpec loadCachedScene(const std::string& cacheDir, const std::string& scenePath,
                          const Overrides& given) {
  const FrameCacheReader cache(cacheDir);
  const CacheManifest& m = cache.manifest();
  auto agrees = [&](const char* flag, const std::string& a, const std::string& b) {
    checkFlagAgrees(cache, flag, a, b, "render --from-cache");
  };
  if (given.width)
    agrees("--size", sizeText(*given.width, *given.height), sizeText(m.width, m.height));
  if (given.fps) agrees("--fps", std::to_string(*given.fps), std::to_string(m.fps));
  if (given.duration) agrees("--duration", num(*given.duration), num(m.duration));
  if (given.dt) agrees("--dt", num(*given.dt), num(m.dt));
  if (given.integrator) agrees("--integrator", *given.integrator, m.integrator);
  if (given.seed) agrees("--seed", std::to_string(*given.seed), std::to_string(m.seed));

  const Overrides o{
      .width = m.width,  // everything the cache records; --gl is the command line's
      .height = m.height,
      .fps = m.fps,
      .duration = m.duration,
      .dt = m.dt,
      .integrator = m.integrator,
      .seed = m.seed,
      .gl = given.gl,  // and the encoder flags (render --crf ...)
      .crf = given.crf,
      .preset = given.preset,
      .maxBytes = given.maxBytes,
      // the overlay the cache records, unless render names one of its own
      .overlay = given.overlay.any() ? given.overlay : OverlayFlags::fromPairs(m.overlayFlags)};
  std::error_code ec;
  if (scenePath.empty() && !fs::is_regular_file(m.sceneFile, ec))
    throw InputError((fs::path(cache.dir()) / "manifest").string() + ": the scene file " +
                     m.sceneFile +
                     " the cache was made from is not there; give it: partsim render "
                     "SCENE.toml --from-cache " +
                     cache.dir());
  return loadScene(scenePath.empty() ? m.sceneFile : scenePath, o);
}

void collectTraceRows(const std::vector<std::unique_ptr<World>>& lanes, TraceRows& rows) {
  rows.t = lanes.front()->particles.t;
  if (lanes.size() == 1) {
    const ParticleSystem& ps = lanes.front()->particles;
    rows.ids.assign(ps.id.begin(), ps.id.end());
    rows.x.assign(ps.x.begin(), ps.x.end());
    rows.v.assign(ps.v.begin(), ps.v.end());
    return;
  }
  const std::size_t n = lanes.size();
  std::vector<std::pair<std::uint64_t, std::pair<std::size_t, std::size_t>>> order;
  for (std::size_t lane = 0; lane < n; ++lane) {
    const ParticleSystem& ps = lanes[lane]->particles;
    for (std::size_t i = 0; i < ps.count(); ++i) order.push_back({ps.id[i] * n + lane, {lane, i}});
  }
  std::sort(order.begin(), order.end());
  rows.ids.clear();
  rows.x.clear();
  rows.v.clear();
  for (const auto& [id, at] : order) {
    const ParticleSystem& ps = lanes[at.first]->particles;
    rows.ids.push_back(id);
    rows.x.insert(rows.x.end(), &ps.x[3 * at.second], &ps.x[3 * at.second] + 3);
    rows.v.insert(rows.v.end(), &ps.v[3 * at.second], &ps.v[3 * at.second] + 3);
  }
}

void parseFrameRange(const std::string& text, RunOptions& opt) {
  long a = -1, b = -1;
  char colon = 0, extra = 0;
  const int n = std::sscanf(text.c_str(), "%ld%c%ld%c", &a, &colon, &b, &extra);
  if (n == 1)
    b = a;
  else if (n != 3 || colon != ':')
    throw InputError("--frames: expected A:B (first and last frame, inclusive, e.g. 0:99), got \"" +
                     text + "\"");
  if (a < 0 || b < a || b > SceneLimits::kMaxFrames)
    throw InputError("--frames " + text + ": expected 0 <= A <= B");
  opt.partial = true;
  opt.firstFrame = static_cast<int>(a);
  opt.lastFrame = static_cast<int>(b);
}

int checkFrameRange(int frames, const RunOptions& opt, const std::string& what) {
  if (!opt.partial) return frames - 1;
  if (opt.lastFrame >= frames)
    throw InputError("--frames " + std::to_string(opt.firstFrame) + ":" +
                     std::to_string(opt.lastFrame) + ": outside " + what +
                     "'s frames 0:" + std::to_string(frames - 1));
  return opt.lastFrame;
}

std::string framesWritten(const RunOptions& opt, int frames) {
  if (!opt.partial) return std::to_string(frames) + " PNG frames";
  return std::to_string(opt.lastFrame - opt.firstFrame + 1) + " PNG frames " +
         std::to_string(opt.firstFrame) + ".." + std::to_string(opt.lastFrame);
}

std::string cacheSummary(const FrameCacheWriter& cache, int frames) {
  char b[256];
  std::snprintf(b, sizeof b,
                "%s/ (frame cache: %d frames, %.2f MB, %.1f KB/frame, %.3f s to "
                "encode and write)",
                cache.dir().c_str(), frames, static_cast<double>(cache.bytes()) / 1e6,
                static_cast<double>(cache.bytes()) / 1e3 / std::max(frames, 1), cache.seconds());
  return b;
}

}  // namespace partsim
