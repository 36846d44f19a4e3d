#include "app/pipeline.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "app/cache_commands.h"
#include "app/frame_loop.h"
#include "app/interrupt.h"
#include "app/memory_estimate.h"
#include "app/progress.h"
#include "app/run_outputs.h"
#include "app/shard.h"
#include "app/substep_report.h"
#include "core/error.h"
#include "core/malloc_policy.h"
#include "core/stopwatch.h"
#include "io/frame_cache.h"
#include "scene/world_builder.h"

namespace partsim {

namespace {

using Lanes = std::vector<std::unique_ptr<World>>;

// A simulated run as the frame loop's stages: frames 0..last are simulated, frames from
// opt.firstFrame on are drawn and traced (--frames A:B), every frame goes to the cache.
class SimulatedRun final : public FrameStages {
 public:
  SimulatedRun(const SceneSpec& spec, const RunOptions& opt, int last);
  void advance(int k) override;  // every lane to spec.frameTime(k), the blow-up guard
  void draw(int k) override;     // the Frame (trails need every frame), frame k in flight
  void write(int k) override;    // trace rows, frame cache
  void finish();                 // drain and publish the outputs
  void printSummary(double wall) const;

 private:
  void advanceLanes(int k);
  bool blurs(int k) const;
  void simulateSubFrames(int k);
  void preroll();  // [scene] preroll: the frames before frame 0, simulated and not output
  void printSimulateLine(std::FILE* out) const;
  void printLane(std::FILE* out, std::size_t lane) const;

  const SceneSpec& spec_;
  const RunOptions& opt_;
  const int frames_;  // simulated: up to the last frame asked for
  RunOutputs outputs_;
  Lanes lanes_;
  StageTimes st_;
  Frame frame_, laneFrame_;
  std::vector<Frame> subFrames_;  // motion blur: frame k's sub-frames, until it is drawn
  TraceRows rows_;
  double stepUsed_ = 0.0;  // the smallest step taken (fixed steps: all equal)
  std::size_t peak_ = 0;   // the most particles alive at once, over all lanes
  std::vector<double> e0_;
  std::vector<FrameRetry> retries_;  // --substep-on-instability
  std::string wrote_;
};

SimulatedRun::SimulatedRun(const SceneSpec& spec, const RunOptions& opt, int last)
    : spec_(spec), opt_(opt), frames_(last + 1) {
  outputs_.openFiles(spec, opt);  // first: an unwritable folder fails before any work is done
  Stopwatch sw;
  lanes_ = buildLanes(spec, &interruptFlag());  // Ctrl-C reaches into the build and the steps
  outputs_.openRenderer(spec, opt, opt.render);
  st_.build = sw.seconds();
  for (const auto& w : lanes_) {
    w->trackEnergyBalance();  // for the summary's balance line
    peak_ += w->particles.count();
    e0_.push_back(w->energy());
  }
}

// Frame k's time; after a preroll of m frames the steps are those of frame k + m of the same
// scene without it (spec.frameTime), so the video is that run's frames from m on.
void SimulatedRun::advanceLanes(int k) {
  const double target = spec_.frameTime(k);
  for (std::size_t lane = 0; lane < lanes_.size(); ++lane) {
    World& w = *lanes_[lane];
    if (opt_.substepOnInstability) {  // retried frames: see retries_ (summary)
      const int halvings = w.advanceToRetrying(target, kMaxSubstepHalvings);
      if (halvings > 0) retries_.push_back({k, static_cast<int>(lane), halvings});
      continue;
    }
    const double h = w.advanceTo(target);
    stepUsed_ = stepUsed_ > 0.0 ? std::min(stepUsed_, h) : h;
  }
}

// [render] motion_blur = N: frame k (k > 0, drawn) is the mean of N pictures at the times
// frameTime(k - 1) + j / (N fps), j = 1 .. N; the last is the frame itself.
bool SimulatedRun::blurs(int k) const {
  return spec_.render.motionBlur > 1 && k > 0 && k >= opt_.firstFrame && outputs_.rendering();
}

// The sub-frames j = 1 .. N-1 of frame k: simulated from the state of frame k-1, which is
// then restored, so that the frame itself (and the trace) is stepped exactly as without
// motion blur (except that an adaptive integrator's proposed step is not in the snapshot:
// with dopri5 the frame is deterministic but not bit-identical to no blur). Each is frame
// k-1's Frame (trails, constraint lines, colliders) with the particles and cloth at the
// sub-frame's time. [compare] is refused with motion blur: one world.
void SimulatedRun::simulateSubFrames(int k) {
  World& w = *lanes_.front();
  const auto start = w.snapshot();
  const int n = spec_.render.motionBlur;
  const int m = spec_.prerollFrames();  // frame k's time is (k + m) / fps
  subFrames_.resize(static_cast<std::size_t>(n - 1));
  for (int j = 1; j < n; ++j) {
    w.advanceTo(static_cast<double>((k - 1 + m) * n + j) / (static_cast<double>(n) * spec_.fps));
    Frame& f = subFrames_[static_cast<std::size_t>(j - 1)];
    f = frame_;
    w.fillMoving(f);
    f.index = k;
  }
  w.restore(*start);
}

// [scene] preroll of m frames: frames -m .. -1 are simulated as every frame is (the steps, the
// guard, the Frame filled so that trails keep their history) but not drawn, traced or cached;
// then the lanes go on to frame 0's time.
void SimulatedRun::preroll() {
  const int m = spec_.prerollFrames();
  const bool fill = outputs_.rendering() || outputs_.cache();
  for (int k = -m; k < 0; ++k) {
    if (k > -m) advanceLanes(k);
    for (auto& w : lanes_) w->checkStable();
    if (fill) fillLanesFrame(spec_, lanes_, frame_, laneFrame_);
  }
  advanceLanes(0);
}

void SimulatedRun::advance(int k) {
  Stopwatch sw;
  if (k == 0 && spec_.prerollFrames() > 0) preroll();  // ends at frame 0's time
  if (blurs(k)) simulateSubFrames(k);
  if (k > 0) advanceLanes(k);
  std::size_t alive = 0;
  for (auto& w : lanes_) {
    w->checkStable();
    alive += w->particles.count();
  }
  peak_ = std::max(peak_, alive);
  st_.simulate += sw.seconds();
}

void SimulatedRun::draw(int k) {
  if (!outputs_.rendering() && !outputs_.cache()) return;
  Stopwatch sw;
  fillLanesFrame(spec_, lanes_, frame_, laneFrame_);  // every frame: trails keep their history
  frame_.index = k;
  st_.render += sw.seconds();
  if (k < opt_.firstFrame) return;  // --frames A:B: before A only simulated
  if (subFrames_.empty()) {
    outputs_.submit(frame_, k);
    return;
  }
  outputs_.submitAveraged(subFrames_, frame_, k);
  subFrames_.clear();
}

void SimulatedRun::write(int k) {
  const bool traced = outputs_.tracing() && k >= opt_.firstFrame;
  if (!traced && !outputs_.cache()) return;
  collectTraceRows(lanes_, rows_);
  if (traced) outputs_.writeTrace(rows_);
  if (outputs_.cache()) outputs_.cache()->write(frame_, rows_);
}

void SimulatedRun::finish() {
  wrote_ = outputs_.finish(spec_, opt_, frames_, st_);
  if (stepUsed_ == 0.0)  // no fixed step taken (retried frames, or frame 0 only)
    stepUsed_ = (1.0 / spec_.fps) / std::ceil((1.0 / spec_.fps) / spec_.dt - 1e-9);
}

// ---- summary --------------------------------------------------------------------------------

void SimulatedRun::printSimulateLine(std::FILE* out) const {
  std::string method = spec_.integrator;  // compare scenes: every lane's
  if (lanes_.size() > 1) {
    method.clear();
    for (const auto& w : lanes_)
      method += (method.empty() ? "" : " | ") + std::string(w->integrator->name());
  }
  if (lanes_.front()->integrator->adaptive())
    std::fprintf(out,
                 "  %-10s %8.3f s   %lld accepted steps, smallest %.4g s, %s (tolerance %g), up to "
                 "%zu particles\n",
                 "simulate", st_.simulate, lanes_.front()->steps(), stepUsed_, method.c_str(),
                 spec_.tolerance, peak_);
  else
    std::fprintf(out, "  %-10s %8.3f s   %lld steps of %.4g s, %s, up to %zu particles\n",
                 "simulate", st_.simulate, lanes_.front()->steps(), stepUsed_, method.c_str(),
                 peak_);
}

// The lane's effects (time, count) and its energy at the start and the end.
void SimulatedRun::printLane(std::FILE* out, std::size_t lane) const {
  const World& world = *lanes_[lane];
  if (lanes_.size() > 1)
    std::fprintf(out, "  lane %zu: %s\n", lane, std::string(world.integrator->name()).c_str());
  std::fprintf(out, "  effects (time, count):");
  for (const auto& e : world.effectTimings()) {
    const char* unit = e.kind == "collider" || e.kind == "contacts" ? "contacts"
                       : e.kind == "emitter"                        ? "emitted"
                       : e.kind == "integrator"                     ? "derivEvals"
                                                                    : "calls";
    std::fprintf(out, "\n    %-10s %-18s %8.3f s  %lld %s", e.kind.c_str(), e.name.c_str(),
                 e.seconds, e.count, unit);
  }
  if (const Constraints* c = world.particles.constraints())
    for (const std::string& line : c->summaryLines())
      std::fprintf(out, "\n  constraints %s", line.c_str());
  const double e0 = e0_[lane], e1 = world.energy();
  std::fprintf(out, "\n  energy     %.6g J -> %.6g J", e0, e1);
  if (!world.energyBalanceMeaningful()) {
    std::fprintf(out, world.flow ? " (velocity fields set v: balance not meaningful)"
                                 : " (emitters add and remove particles: balance not meaningful)");
    std::fprintf(out, "\n");
    return;
  }
  const World::EnergyBalance* b = world.energyBalance();  // null: W_nc = 0 by construction
  const double work = b ? b->work() : 0.0, balance = e1 - e0 - work;
  std::fprintf(out, "\n  balance    E - E0 - W_nc = %+.3g J", balance);
  if (std::abs(e0) > 0) std::fprintf(out, " (%+.3g %% of |E0|)", 100.0 * balance / std::abs(e0));
  if (b)
    std::fprintf(out, ", W_nc = %.6g J (forces %.6g J, collisions %.6g J)", work, b->forceWork,
                 b->collisionWork);
  else
    std::fprintf(out, ", W_nc = 0 (conservative forces only)");
  std::fprintf(out, "\n");
}

void SimulatedRun::printSummary(double wall) const {
  std::FILE* out = summaryFile(opt_);
  std::fprintf(out, "partsim %s: %s, %d frames", opt_.command.c_str(), spec_.name.c_str(), frames_);
  if (opt_.render) std::fprintf(out, " at %dx%d", spec_.render.width, spec_.render.height);
  std::fprintf(out, " in %.2f s (%.1f frames/s)\n", wall, wall > 0 ? frames_ / wall : 0.0);
  std::fprintf(out, "  %-10s %8.3f s\n", "build", st_.build);
  printSimulateLine(out);
  outputs_.printOutputLines(out, st_);
  printShardLine(out, opt_, spec_.frameCount());
  for (std::size_t lane = 0; lane < lanes_.size(); ++lane) printLane(out, lane);
  if (!wrote_.empty()) std::fprintf(out, "  wrote      %s\n", wrote_.c_str());
  std::fflush(out);
  if (opt_.substepOnInstability) printRetries(opt_, retries_, lanes_.size() > 1);
}

}  // namespace

int runPipeline(const SceneSpec& spec, const RunOptions& options) {
  RunOptions opt = options;
  if (!applyShard(opt, spec.frameCount())) {  // an empty shard: nothing to draw, success
    printShardLine(summaryFile(opt), opt, spec.frameCount());
    return kExitOk;
  }
  if (!opt.fromCache.empty()) return renderFromCache(spec, opt);
  const int last = checkFrameRange(spec.frameCount(), opt, "the scene");
  checkMemory(spec, estimateMemory(spec, runShape(opt)), opt.force);  // before anything exists
  Stopwatch wall;
  installInterruptHandlers();
  keepFreedMemory();  // frame buffers are reused, not re-faulted every frame

  SimulatedRun run(spec, opt, last);
  Progress progress(last + 1, opt.quiet);
  const int rc = runFrameLoop({.first = 0, .last = last, .total = last + 1}, progress, run);
  if (rc != kExitOk) return rc;
  run.finish();
  progress.finish();
  run.printSummary(wall.seconds());
  return kExitOk;
}

}  // namespace partsim
