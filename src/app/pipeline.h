// pipeline.h — the one-way pipeline of a run: scene -> World -> (Frame -> Renderer ->
// Image -> PNG/MP4 sinks) and/or trace, with progress and the closing summary.
// `partsim render` and `partsim simulate` are both this loop; simulate has no renderer
// (no GL context is created).
#pragma once

#include <cstdio>
#include <optional>
#include <string>

#include "core/image.h"
#include "scene/overrides.h"
#include "scene/scene_spec.h"

namespace partsim {

struct Frame;
class Renderer;
class VideoSink;
class PngSink;

struct RunOptions {
  bool render = false;  // create a renderer and draw frames
  std::string outDir;   // render: where frames and the video go ("" = output/<name>)
  bool png = true, video = true;
  std::string tracePath;  // "" = no trace
  bool quiet = false;
  std::string command = "render";   // for the summary
  std::FILE* summaryOut = nullptr;  // where the closing summary goes (nullptr: stdout)
  // Frame cache and shards (app/cache_commands.h):
  std::string cacheDir;   // simulate: also store every frame's state in this cache folder
  std::string fromCache;  // render: draw the frames stored in this cache (no simulation)
  bool partial = false;   // render --frames A:B: only frames first..last, no MP4, other
  int firstFrame = 0;     // frames in the output folder stay (a shard)
  int lastFrame = -1;     // inclusive; -1: the last frame
  // --substep-on-instability: a frame where the blow-up guard fires is retried from its
  // start at dt/2, dt/4, … (up to kMaxSubstepHalvings halvings, then exit 3).
  bool substepOnInstability = false;
};
inline constexpr int kMaxSubstepHalvings = 8;  // down to dt/256

int runPipeline(const SceneSpec& spec, const RunOptions& opt);

// Whether render loops overlap frame k's rasterisation with handing frame k-1 to the sinks
// (Renderer::submit); PARTSIM_RENDER_OVERLAP=0 turns it off (the serial order, for A/B runs).
bool renderOverlap();

// The render loops' one frame in flight (runPipeline, render --from-cache): frame k is
// submitted and rasterised on llvmpipe's threads while the caller hands frame k-1's image to
// the sinks and prepares frame k+1; frame k is read back just before frame k+1 is submitted.
// Serial (read back right after the submit) when renderOverlap() is false.
class FramesInFlight {
 public:
  FramesInFlight(Renderer& renderer, VideoSink* video, PngSink* png);
  void submit(const Frame& frame, int index);
  void finish();  // reads back the last frame and hands it to the sinks
  double render = 0.0, readback = 0.0, sinkWait = 0.0;  // seconds spent in each

 private:
  void readSubmitted();
  void pushImage();
  Renderer& renderer_;
  VideoSink* video_;
  PngSink* png_;
  const bool overlap_;
  Image image_;
  int submitted_ = -1;   // submitted and not read back yet, or -1
  int imageIndex_ = -1;  // the frame in image_, not yet handed to the sinks, or -1
};

}  // namespace partsim
