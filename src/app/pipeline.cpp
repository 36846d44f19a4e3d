#include "app/pipeline.h"

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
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

// Whether a render simulates on its own thread (SimulationThread);
// PARTSIM_SIM_THREAD=0 turns it off (the frame loop simulates, for A/B runs and tests).
bool simulationThreadWanted() {
  const char* env = std::getenv("PARTSIM_SIM_THREAD");
  return env == nullptr || std::strcmp(env, "0") != 0;
}

// What the simulation hands the picture side for one frame: the Frame (when rendering or
// caching), motion blur's sub-frames, the trace rows (when tracing or caching). Frame is the
// only thing the renderer sees.
struct SimulatedFrame {
  Frame frame;
  std::vector<Frame> subFrames;
  TraceRows rows;
};

// The simulation of frames first..last on a thread of its own, one frame ahead of the frame
// loop: while the loop draws, reads back and writes frame k, this thread simulates frame k+1
// (and k+2 once k+1 is handed over). `simulate(k, out)` is called for k = first..last in
// order, only on this thread, so the World and its thread pool (core/parallel.h) are used by
// one thread, as in the serial loop: the same steps, the same bits. Handoff: one slot; frame k
// moves into it once the loop took frame k-1 (the buffers are swapped, not copied). An error
// (InterruptedError, an instability, anything) ends the thread; take() of that frame rethrows
// it on the loop's thread, after every earlier frame was taken, so the run stops where the
// serial loop would have. The destructor stops the thread (after the frame it is simulating)
// and joins it.
class SimulationThread {
 public:
  using Simulate = std::function<void(int, SimulatedFrame&)>;
  SimulationThread(int first, int last, Simulate simulate)
      : simulate_(std::move(simulate)), thread_([this, first, last] { loop(first, last); }) {}
  ~SimulationThread() {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    changed_.notify_all();
    thread_.join();
  }
  SimulationThread(const SimulationThread&) = delete;
  SimulationThread& operator=(const SimulationThread&) = delete;

  // Waits for the next frame and swaps it into `into`; rethrows the simulation's error.
  void take(SimulatedFrame& into) {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [this] { return full_ || error_; });
    if (!full_) std::rethrow_exception(error_);
    std::swap(into, slot_);
    full_ = false;
    lock.unlock();
    changed_.notify_all();
  }

 private:
  void loop(int first, int last) {
    SimulatedFrame work;
    for (int k = first; k <= last; ++k) {
      try {
        simulate_(k, work);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(mutex_);
        error_ = std::current_exception();
        changed_.notify_all();
        return;
      }
      std::unique_lock<std::mutex> lock(mutex_);
      changed_.wait(lock, [this] { return !full_ || stop_; });
      if (stop_) return;
      std::swap(work, slot_);
      full_ = true;
      lock.unlock();
      changed_.notify_all();
    }
  }

  Simulate simulate_;
  std::mutex mutex_;
  std::condition_variable changed_;
  SimulatedFrame slot_;
  bool full_ = false;  // slot_ holds the next frame
  bool stop_ = false;
  std::exception_ptr error_;
  std::thread thread_;  // last: started once the members above exist
};

// A simulated run as the frame loop's stages: frames 0..last are simulated, frames from
// opt.firstFrame on are drawn and traced (--frames A:B), every frame goes to the cache. A
// render simulates on a SimulationThread (advance(k) takes frame k from it); otherwise, or
// with PARTSIM_SIM_THREAD=0, advance(k) simulates it.
class SimulatedRun final : public FrameStages {
 public:
  SimulatedRun(const SceneSpec& spec, const RunOptions& opt, int last);
  ~SimulatedRun() override;
  SimulatedRun(const SimulatedRun&) = delete;
  SimulatedRun& operator=(const SimulatedRun&) = delete;
  void advance(int k) override;  // frame k's state into current_ (simulated or taken)
  void draw(int k) override;     // frame k to the renderer: frame k in flight
  void write(int k) override;    // trace rows, frame cache
  void finish();                 // drain and publish the outputs
  void printSummary(double wall) const;

 private:
  void simulate(int k, SimulatedFrame& out);  // lanes to frame k's time, its Frame and rows
  void advanceLanes(int k);
  bool blurs(int k) const;
  void simulateSubFrames(int k, std::vector<Frame>& subFrames);
  void preroll();  // [scene] preroll: the frames before frame 0, simulated and not output
  void printSimulateLine(std::FILE* out) const;
  void printLane(std::FILE* out, std::size_t lane) const;

  const SceneSpec& spec_;
  const RunOptions& opt_;
  const int frames_;  // simulated: up to the last frame asked for
  RunOutputs outputs_;
  Lanes lanes_;
  StageTimes st_;
  // The simulation's side (on the SimulationThread when there is one): frame_ keeps the
  // previous frame's Frame (trails need every frame's history), laneFrame_ is scratch.
  Frame frame_, laneFrame_;
  double stepUsed_ = 0.0;  // the smallest step taken (fixed steps: all equal)
  std::size_t peak_ = 0;   // the most particles alive at once, over all lanes
  std::vector<double> e0_;
  std::vector<FrameRetry> retries_;  // --substep-on-instability
  // The frame loop's side: the frame being drawn and written.
  SimulatedFrame current_;
  std::unique_ptr<SimulationThread> simThread_;  // null: advance() simulates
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
  if (outputs_.rendering() && simulationThreadWanted())
    simThread_ = std::make_unique<SimulationThread>(
        0, last, [this](int k, SimulatedFrame& out) { simulate(k, out); });
}

SimulatedRun::~SimulatedRun() { simThread_.reset(); }  // before the lanes it steps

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
void SimulatedRun::simulateSubFrames(int k, std::vector<Frame>& subFrames) {
  World& w = *lanes_.front();
  const auto start = w.snapshot();
  const int n = spec_.render.motionBlur;
  const int m = spec_.prerollFrames();  // frame k's time is (k + m) / fps
  subFrames.resize(static_cast<std::size_t>(n - 1));
  for (int j = 1; j < n; ++j) {
    w.advanceTo(static_cast<double>((k - 1 + m) * n + j) / (static_cast<double>(n) * spec_.fps));
    Frame& f = subFrames[static_cast<std::size_t>(j - 1)];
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

// Frame k on the simulation's side: the steps and the guard, then (when rendering or caching)
// its Frame, filled every frame because trails keep their history, and (when tracing or
// caching) its trace rows.
void SimulatedRun::simulate(int k, SimulatedFrame& out) {
  Stopwatch sw;
  if (k == 0 && spec_.prerollFrames() > 0) preroll();  // ends at frame 0's time
  if (blurs(k))
    simulateSubFrames(k, out.subFrames);
  else
    out.subFrames.clear();
  if (k > 0) advanceLanes(k);
  std::size_t alive = 0;
  for (auto& w : lanes_) {
    w->checkStable();
    alive += w->particles.count();
  }
  peak_ = std::max(peak_, alive);
  st_.simulate += sw.seconds();
  if (outputs_.rendering() || outputs_.cache()) {
    sw.restart();
    fillLanesFrame(spec_, lanes_, frame_, laneFrame_);
    frame_.index = k;
    out.frame = frame_;
    st_.render += sw.seconds();
  }
  const bool traced = outputs_.tracing() && k >= opt_.firstFrame;
  if (traced || outputs_.cache()) collectTraceRows(lanes_, out.rows);
}

void SimulatedRun::advance(int k) {
  if (simThread_)
    simThread_->take(current_);  // frame k: they come in order
  else
    simulate(k, current_);
}

void SimulatedRun::draw(int k) {
  if (!outputs_.rendering() || k < opt_.firstFrame)
    return;  // --frames A:B: before A only simulated
  if (current_.subFrames.empty())
    outputs_.submit(current_.frame, k);
  else
    outputs_.submitAveraged(current_.subFrames, current_.frame, k);
}

void SimulatedRun::write(int k) {
  if (outputs_.tracing() && k >= opt_.firstFrame) outputs_.writeTrace(current_.rows);
  if (outputs_.cache()) outputs_.cache()->write(current_.frame, current_.rows);
}

void SimulatedRun::finish() {
  simThread_.reset();  // it has handed over the last frame: its counters are final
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
