// pipeline.h — the one-way pipeline of a run: scene -> World -> (Frame -> Renderer ->
// Image -> PNG/MP4 sinks) and/or trace and frame cache, with progress and the closing
// summary. `partsim render` and `partsim simulate` are both this pipeline; simulate has no
// renderer (no GL context is created).
#pragma once

#include <cstdio>
#include <string>

#include "scene/overrides.h"
#include "scene/scene_spec.h"

namespace partsim {

struct RunOptions {
  bool render = false;  // create a renderer and draw frames
  std::string outDir;   // render: where frames and the video go ("" = output/<name>)
  bool png = true, video = true;
  bool gif = false;       // render --gif: also DIR/<name>.gif (io/gif_sink.h)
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
  // render --shard (app/shard.h): shard shardIndex of shardCount, turned into the frame range
  // above once the frame count is known; shardOrigin names where it came from (Slurm, ...).
  int shardIndex = 0, shardCount = 0;  // shardCount 0: no --shard
  std::string shardOrigin;
  // --substep-on-instability: a frame where the blow-up guard fires is retried from its
  // start at dt/2, dt/4, … (up to kMaxSubstepHalvings halvings, then exit 3).
  bool substepOnInstability = false;
  // --force: run even when the memory estimate exceeds what is available (memory_estimate.h).
  bool force = false;
};
inline constexpr int kMaxSubstepHalvings = 8;  // down to dt/256

// `partsim render` and `partsim simulate` (and each scene of `gallery`): the stages are
// open outputs -> build world, renderer and sinks -> frame loop (app/frame_loop.h) ->
// finish -> summary. With opt.fromCache, `render --from-cache` (cache_commands.h).
int runPipeline(const SceneSpec& spec, const RunOptions& opt);

}  // namespace partsim
