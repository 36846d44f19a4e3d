// render_from_cache.cpp — `partsim render SCENE --from-cache DIR [--frames A:B]`: draws the
// frames that `simulate --cache DIR` stored, with the renderer and sinks of `render`, and
// never simulates. Stages: open and check the cache -> verify the range's files -> open the
// outputs -> frame loop (read -> draw -> trace) -> finish -> summary.
#include <cstdio>

#include "app/cache_commands.h"
#include "app/frame_loop.h"
#include "app/interrupt.h"
#include "app/progress.h"
#include "app/run_outputs.h"
#include "app/shard.h"
#include "core/error.h"
#include "core/stopwatch.h"
#include "io/frame_cache.h"

namespace partsim {

namespace {

// The cached frames first..last as the frame loop's stages.
class CachedRun final : public FrameStages {
 public:
  CachedRun(const SceneSpec& spec, const RunOptions& opt);
  void advance(int k) override;  // read, inflate and decode frame k
  void draw(int k) override;     // frame k in flight
  void write(int k) override;    // its trace rows
  void finish() { wrote_ = outputs_.finish(spec_, opt_, total_, st_); }
  void printSummary(double wall) const;

  int first() const { return first_; }
  int last() const { return last_; }
  int count() const { return last_ - first_ + 1; }

 private:
  void verify();

  const SceneSpec& spec_;
  const RunOptions& opt_;
  FrameCacheReader cache_;
  const int total_;  // the frames in the cache
  int first_ = 0, last_ = 0;
  RunOutputs outputs_;
  StageTimes st_;
  Frame frame_;
  TraceRows rows_;
  std::string wrote_;
};

CachedRun::CachedRun(const SceneSpec& spec, const RunOptions& opt)
    : spec_(spec), opt_(opt), cache_(opt.fromCache), total_(cache_.manifest().frames) {
  checkCacheMatches(cache_, spec);
  last_ = checkFrameRange(total_, opt, "the cache " + cache_.dir());
  first_ = opt.partial ? opt.firstFrame : 0;
  verify();
  outputs_.openFiles(spec, opt);
  Stopwatch sw;
  outputs_.openRenderer(spec, opt, outputs_.hasFolder());
  st_.build = sw.seconds();
}

// Every file of the range is checked before anything is written: a corrupt cache fails at
// once and leaves the output folder as it was.
void CachedRun::verify() {
  Stopwatch sw;
  for (int k = first_; k <= last_; ++k) cache_.verify(k);
  st_.verify = sw.seconds();
}

void CachedRun::advance(int k) {
  Stopwatch sw;
  cache_.read(k, frame_, rows_);
  st_.read += sw.seconds();
}

void CachedRun::draw(int k) { outputs_.submit(frame_, k); }

void CachedRun::write(int) {
  if (outputs_.tracing()) outputs_.writeTrace(rows_);
}

void CachedRun::printSummary(double wall) const {
  std::FILE* out = summaryFile(opt_);
  std::fprintf(out, "partsim render: %s, frames %d..%d of %d from the cache %s/",
               spec_.name.c_str(), first_, last_, total_, cache_.dir().c_str());
  if (outputs_.rendering()) std::fprintf(out, " at %dx%d", spec_.render.width, spec_.render.height);
  std::fprintf(out, " in %.2f s (%.1f frames/s)\n", wall, wall > 0 ? count() / wall : 0.0);
  std::fprintf(out, "  %-10s %8.3f s   checksums of %d frame files\n", "verify", st_.verify,
               count());
  std::fprintf(out, "  %-10s %8.3f s\n", "build", st_.build);
  std::fprintf(out, "  %-10s %8.3f s   read, inflate and decode (no simulation)\n", "read",
               st_.read);
  outputs_.printOutputLines(out, st_);
  printShardLine(out, opt_, total_);
  if (!wrote_.empty()) std::fprintf(out, "  wrote      %s\n", wrote_.c_str());
  std::fflush(out);
}

}  // namespace

int renderFromCache(const SceneSpec& spec, const RunOptions& opt) {
  if (spec.render.motionBlur > 1)  // the cache holds the frames, not the times between them
    throw InputError(spec.path +
                     ": [render] motion_blur = " + std::to_string(spec.render.motionBlur) +
                     " needs the simulation between frames, which a frame cache does not hold; "
                     "render the scene without --from-cache");
  Stopwatch wall;
  installInterruptHandlers();
  CachedRun run(spec, opt);
  Progress progress(run.count(), opt.quiet);
  const int rc = runFrameLoop({.first = run.first(), .last = run.last()}, progress, run);
  if (rc != kExitOk) return rc;
  run.finish();
  progress.finish();
  run.printSummary(wall.seconds());
  return kExitOk;
}

}  // namespace partsim
