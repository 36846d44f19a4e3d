// cache_commands.h — rendering that scales out: `simulate --cache DIR` stores every frame's
// state (io/frame_cache.h), `render --from-cache DIR --frames A:B` draws a range of frames
// from it (shards can share one output folder), `assemble DIR` encodes the PNG frames into
// the MP4 with the encoder settings of `render`.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "app/pipeline.h"
#include "core/frame_state.h"
#include "io/frame_cache.h"
#include "sim/world.h"

namespace partsim {

// What a cache made from `spec` records; `key` hashes the scene file's bytes and the settings
// the simulation depends on (fps, duration, dt, integrator, seed).
CacheManifest cacheManifestFor(const SceneSpec& spec);
std::string sceneFileHash(const std::string& path);  // 16 hex digits of the file's bytes
std::string shortestText(double d);                  // the shortest text that reads back as d
// `render --from-cache DIR [SCENE]`: the scene (SCENE, else the file the manifest names)
// loaded with the settings the cache records — size, fps, duration, dt, integrator, seed —
// and --gl from `given`. A flag in `given` that differs from the cache is an InputError
// naming both values (checkFlagAgrees).
SceneSpec loadCachedScene(const std::string& cacheDir, const std::string& scenePath,
                          const Overrides& given);
// InputError "FLAG GIVEN contradicts the frame cache DIR, made with FLAG RECORDED ..." unless
// the two texts are equal; `command` is named as the one that takes the value from the cache.
void checkFlagAgrees(const FrameCacheReader& cache, const std::string& flag,
                     const std::string& given, const std::string& recorded,
                     const std::string& command);
std::unique_ptr<FrameCacheWriter> openCacheWriter(const SceneSpec& spec, const std::string& dir);
// InputError naming the manifest and the first setting that differs from `spec`'s.
void checkCacheMatches(const FrameCacheReader& cache, const SceneSpec& spec);

// The trace rows of all lanes at this moment: one lane as it is; several (compare scenes)
// merged, lane L's particle i traced as id i·lanes + L, ordered by id.
void collectTraceRows(const std::vector<std::unique_ptr<World>>& lanes, TraceRows& rows);

// "A:B" (inclusive) or "K" into opt.firstFrame/lastFrame, opt.partial = true.
void parseFrameRange(const std::string& text, RunOptions& opt);
// The last frame to produce: opt's range checked against `frames` (InputError naming --frames
// and `what` when outside), or frames - 1 without --frames.
int checkFrameRange(int frames, const RunOptions& opt, const std::string& what);
std::string framesWritten(const RunOptions& opt, int frames);  // "31 PNG frames", "10 ... 5..14"
std::string cacheSummary(const FrameCacheWriter& cache, int frames);

// `partsim render SCENE --from-cache DIR [--frames A:B]`.
int renderFromCache(const SceneSpec& spec, const RunOptions& opt);

struct AssembleOptions {
  std::string dir;      // folder of frame_NNNNN.png
  std::string out;      // "" = DIR/<scene name or folder name>.mp4
  std::string cache;    // optional: fps, [video] settings, name, frame count and size from
                        // this frame cache's manifest (--scene, --fps, --duration must agree)
  std::string scene;    // optional: fps, [video] settings, name and frame count from this scene
  int fps = 0;          // 0: the scene's, else 30
  double duration = 0;  // > 0: overrides the scene's (for its frame count)
  int crf = -1;         // < 0: the scene's [video] crf, else 20
  std::string preset;   // "": the scene's, else veryfast
  std::uint64_t maxBytes = 0;  // > 0: the MP4 at most this size (else the scene's max_size)
  int shards = 0;              // > 0: missing frames are also named by their shard of this many
  bool check = false;          // only check that the frames are complete; no MP4
  bool quiet = false;
};
int cmdAssemble(const AssembleOptions& o);

}  // namespace partsim
