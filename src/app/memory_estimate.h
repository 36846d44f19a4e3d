// memory_estimate.h — how much memory a run will need, estimated from the scene before
// anything is built, and how much this process may still use. `check`, `render` and
// `simulate` (and each scene of `gallery`) refuse a run whose estimate exceeds what is
// available, with exit 2 and the estimate; `--force` runs it anyway. The model and its
// calibration (peak RSS of measured runs): docs/notes-app.md#memory_estimateh.
#pragma once

#include <string>

#include "app/pipeline.h"
#include "scene/scene_spec.h"

namespace partsim {

// What a run writes, as far as memory is concerned.
struct RunShape {
  bool render = false;  // a renderer (GL context, framebuffers, llvmpipe's scene)
  bool png = false;     // PNG workers and their queue
  bool video = false;   // the H.264 encoder
  bool gif = false;     // the GIF's kept frames (io/gif_sink.h)
  bool trace = false;   // trace rows (--trace, --cache)
  bool cache = false;   // frames stored in a frame cache (--cache)
};

// What a `render` or `simulate` run with these options writes.
RunShape runShape(const RunOptions& opt);

// Bytes, by part of the run (each counts every [compare] lane).
struct MemoryEstimate {
  double simulation = 0.0;  // particles, forces and springs, the integrator's vectors, frames
  double trails = 0.0;      // the trail history and its drawing
  double render = 0.0;      // framebuffers, llvmpipe's binned geometry, PNG workers
  double encoder = 0.0;     // libx264's frames and lookahead, the MP4 muxer's index; the GIF's
                            // frames, all kept until its palette is made
  double base = 0.0;        // the process itself: libraries, threads, a GL context
  double total() const { return simulation + trails + render + encoder + base; }
  // "about 14.2 GB (simulation 1.1 GB, trails 12.0 GB, render 0.2 GB, encoder 0.1 GB)"
  std::string describe() const;
};

MemoryEstimate estimateMemory(const SceneSpec& spec, const RunShape& shape);

// The bytes this process may still use: the least of the kernel's MemAvailable, the cgroup's
// memory.max less memory.current, RLIMIT_AS less the address space in use and RLIMIT_DATA
// less the data in use. `limit` names the one that decided ("MemAvailable", "RLIMIT_AS", ...).
double availableMemory(std::string* limit = nullptr);

// "1.5 GB", "820 MB", "12 KB" (powers of 1000, 3 significant digits).
std::string formatBytes(double bytes);

// Throws InputError "<scene file>: the run needs about ... but only ... is available ...;
// ... or pass --force to try anyway" when the estimate exceeds availableMemory() and not
// `force`.
void checkMemory(const SceneSpec& spec, const MemoryEstimate& estimate, bool force);

}  // namespace partsim
