// memory_estimate.cpp — the model of memory_estimate.h. Each constant is bytes per item,
// measured (peak RSS differences between runs that change one count; docs/notes-app.md
// #memory_estimateh gives the runs) and rounded up.
#include "app/memory_estimate.h"

#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <thread>

#include "core/error.h"
#include "io/gif_sink.h"

namespace partsim {
namespace {

// ---- the model ---------------------------------------------------------------------------

constexpr double kParticleBytes = 150;  // state, accumulators, frame arrays, removal scratch
constexpr double kTraceBytes = 64;      // trace rows (ids, x, v) per particle
constexpr double kContactBytes = 260;   // [collisions] particles: bodies, grid, contact lists
constexpr double kSpringBytes = 90;     // a spring; implicit-euler: kImplicitSpringBytes
constexpr double kImplicitSpringBytes = 240;
constexpr double kClothSpringsPerParticle = 6;  // structural, shear, bend: about 2 each
constexpr double kTrailPointBytes = 180;        // drawn: ring, polyline, strip, llvmpipe's lines
constexpr double kCachedTrailPointBytes = 40;   // simulate --cache: ring and polyline
constexpr double kDrawnParticleBytes = 360;     // sphere pass arrays, GL buffers, llvmpipe's bins
constexpr double kSampleBytes = 8;              // colour + depth per MSAA sample
constexpr double kResolvePixelBytes = 8;        // the resolve target and the read-back image
constexpr double kEncoderPixelBytes = 28;       // libx264 (veryfast): frames, lookahead
constexpr double kEncoderBase = 25e6;
// libavformat's MP4 muxer keeps a 64-byte sample entry (MOVIentry) per frame until it writes
// the index at the end (a non-fragmented MP4, +faststart), in an array grown by realloc: the
// ~115 to 180 bytes of RSS per frame that `render` grows by (docs/notes-app.md).
constexpr double kEncoderFrameBytes = 200;
constexpr double kBaseSimulate = 35e6;  // the process, its threads, no GL
constexpr double kBaseRender = 120e6;   // with a GL context (llvmpipe, LLVM's JIT)

// The integrator's own vectors per particle, beyond kParticleBytes, on the general path (the
// blocked fast path of a separable system needs less).
double integratorBytes(const std::string& name) {
  if (name == "dopri5") return 520;
  if (name == "implicit-euler") return 460;  // CG vectors, preconditioner blocks and levels
  if (name == "verlet") return 210;
  if (name == "midpoint") return 160;
  if (name == "rk4") return 140;
  if (name == "euler") return 120;
  return 60;  // symplectic-euler
}

double laneCount(const SceneSpec& spec) {
  return static_cast<double>(std::max<std::size_t>(1, spec.compareIntegrators.size()));
}

// Emitted particles: the state arrays grow by doubling, so up to twice their live count.
double emittedParticles(const SceneSpec& spec) {
  SceneSpec fixedOnly = spec;
  fixedOnly.emitters.clear();
  return static_cast<double>(spec.maxParticleEstimate() - fixedOnly.maxParticleEstimate());
}

double simulationBytes(const SceneSpec& spec, const RunShape& shape) {
  double total = 0.0;
  const double n = static_cast<double>(spec.maxParticleEstimate());
  const double growth = emittedParticles(spec) * kParticleBytes;
  double cloth = 0.0;
  for (const auto& c : spec.cloths) cloth += static_cast<double>(c.params.nu) * c.params.nv;
  const double springs =
      static_cast<double>(spec.springs.size()) + kClothSpringsPerParticle * cloth;
  const std::vector<std::string> one{spec.integrator};
  for (const std::string& name : spec.compareIntegrators.empty() ? one : spec.compareIntegrators) {
    const double perSpring = name == "implicit-euler" ? kImplicitSpringBytes : kSpringBytes;
    total += n * (kParticleBytes + integratorBytes(name) + (shape.trace ? kTraceBytes : 0.0) +
                  (spec.collisions.particles ? kContactBytes : 0.0)) +
             growth + springs * perSpring;
  }
  return total;
}

// ---- what is available -----------------------------------------------------------------------

// A "Key:   123 kB" line of /proc/meminfo or /proc/self/status, in bytes (-1: none).
double procField(const char* file, const std::string& key) {
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line))
    if (line.compare(0, key.size() + 1, key + ":") == 0) {
      std::istringstream v(line.substr(key.size() + 1));
      double kb = -1.0;
      v >> kb;
      return kb < 0 ? -1.0 : kb * 1024.0;
    }
  return -1.0;
}

// A cgroup v2 file holding a number of bytes (or "max"): -1 when absent or unlimited.
double cgroupValue(const std::string& name) {
  std::ifstream in("/sys/fs/cgroup/" + name);
  std::string v;
  if (!(in >> v) || v == "max") return -1.0;
  try {
    return std::stod(v);
  } catch (const std::exception&) {
    return -1.0;
  }
}

// The soft limit of `resource` less `used`, or -1 when unlimited.
double rlimitLeft(int resource, double used) {
  rlimit lim{};
  if (getrlimit(resource, &lim) != 0 || lim.rlim_cur == RLIM_INFINITY) return -1.0;
  return std::max(0.0, static_cast<double>(lim.rlim_cur) - std::max(0.0, used));
}

}  // namespace

RunShape runShape(const RunOptions& opt) {
  return {.render = opt.render,
          .png = opt.render && opt.png,
          .video = opt.render && opt.video && !opt.partial,
          .gif = opt.render && opt.gif && !opt.partial,
          .trace = !opt.tracePath.empty() || !opt.cacheDir.empty(),
          .cache = !opt.cacheDir.empty()};
}

std::string formatBytes(double bytes) {
  const char* units[] = {"B", "KB", "MB", "GB", "TB", "PB"};
  int u = 0;
  while (bytes >= 999.5 && u < 5) bytes /= 1000.0, ++u;
  char buf[32];
  std::snprintf(buf, sizeof buf, u == 0 ? "%.0f %s" : "%.3g %s", bytes, units[u]);
  return buf;
}

std::string MemoryEstimate::describe() const {
  std::string s = "about " + formatBytes(total()) + " (simulation " + formatBytes(simulation);
  if (trails > 0) s += ", trails " + formatBytes(trails);
  if (render > 0) s += ", render " + formatBytes(render);
  if (encoder > 0) s += ", encoder " + formatBytes(encoder);
  return s + ", process " + formatBytes(base) + ")";
}

MemoryEstimate estimateMemory(const SceneSpec& spec, const RunShape& shape) {
  MemoryEstimate e;
  const double lanes = laneCount(spec);
  const double drawn = static_cast<double>(spec.maxParticleEstimate()) * lanes;
  e.simulation = simulationBytes(spec, shape);
  // Trails are recorded when frames are made: to draw them, or to store them in a cache.
  // With trail_particles, only the chosen particles (in every lane) have a history.
  const double traced = spec.draw.trailParticles.empty()
                            ? drawn
                            : static_cast<double>(spec.draw.trailParticles.size()) * lanes;
  if (spec.trails > 0 && (shape.render || shape.cache))
    e.trails = traced * spec.trails * (shape.render ? kTrailPointBytes : kCachedTrailPointBytes);
  const double pixels = static_cast<double>(spec.render.width) * spec.render.height;
  if (shape.render) {
    const double workers = std::max(1u, std::thread::hardware_concurrency());
    // The MSAA samples and the kept background's copy of them (a still camera, a ground), the
    // resolve target and read-back image, the drop-shadow layer (1 byte), the drawn particles; with
    // PNG frames, an image per worker and two per worker in the queue.
    const double kept = spec.render.ground ? 2.0 : 1.0;  // the kept background: with the ground
    e.render = pixels * (kept * kSampleBytes * spec.render.msaa + kResolvePixelBytes + 1.0) +
               drawn * kDrawnParticleBytes + (shape.png ? pixels * 4.0 * (3.0 * workers) : 0.0);
    // motion_blur = N: the N - 1 sub-frames' particle arrays (xyz, rgb, radius: 7 floats) and
    // the float sum of the N pictures (4 floats per pixel, render/image_average.h).
    if (spec.render.motionBlur > 1)
      e.render +=
          (spec.render.motionBlur - 1) * drawn * 7.0 * sizeof(float) + pixels * 4.0 * sizeof(float);
  }
  if (shape.video)
    e.encoder = kEncoderBase + pixels * kEncoderPixelBytes +
                static_cast<double>(spec.frameCount()) * kEncoderFrameBytes;
  if (shape.gif) {
    const GifShape g = gifShape(spec.render.width, spec.render.height, spec.fps, GifOptions{});
    const double kept = std::ceil(static_cast<double>(spec.frameCount()) / g.step);
    e.encoder += kept * g.width * g.height * 4.0;
  }
  e.base = shape.render ? kBaseRender : kBaseSimulate;
  return e;
}

double availableMemory(std::string* limit) {
  double best = std::numeric_limits<double>::infinity();
  const auto consider = [&](double v, const char* name) {
    if (v >= 0.0 && v < best) {
      best = v;
      if (limit) *limit = name;
    }
  };
  consider(procField("/proc/meminfo", "MemAvailable"), "MemAvailable");
  const double cgMax = cgroupValue("memory.max"), cgUsed = cgroupValue("memory.current");
  if (cgMax >= 0.0)
    consider(std::max(0.0, cgMax - std::max(0.0, cgUsed)), "the cgroup's memory.max");
  consider(rlimitLeft(RLIMIT_AS, procField("/proc/self/status", "VmSize")), "RLIMIT_AS");
  consider(rlimitLeft(RLIMIT_DATA, procField("/proc/self/status", "VmData")), "RLIMIT_DATA");
  return best;
}

void checkMemory(const SceneSpec& spec, const MemoryEstimate& estimate, bool force) {
  if (force) return;
  std::string limit;
  const double available = availableMemory(&limit);
  if (estimate.total() <= available) return;
  throw InputError(spec.path + ": the run needs " + estimate.describe() + " but only " +
                   formatBytes(available) + " is available (" + limit +
                   "); make the scene smaller (particles, trails, --size), or pass --force to "
                   "try anyway");
}

}  // namespace partsim
