#include "app/pipeline.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <thread>

#include "app/cache_commands.h"
#include "app/interrupt.h"
#include "app/progress.h"
#include "app/substep_report.h"
#include "core/error.h"
#include "core/malloc_policy.h"
#include "core/stopwatch.h"
#include "io/frame_cache.h"
#include "io/png_sink.h"
#include "io/staging_dir.h"
#include "io/trace.h"
#include "io/video_sink.h"
#include "render/renderer.h"
#include "scene/world_builder.h"

namespace partsim {

namespace {

struct StageTimes {
  double build = 0, simulate = 0, render = 0, readback = 0, sinkWait = 0, trace = 0;
};

using Lanes = std::vector<std::unique_ptr<World>>;

void printSummary(const SceneSpec& spec, const RunOptions& opt, const Lanes& lanes, int frames,
                  double wall, const StageTimes& st, double pngSeconds, double encodeSeconds,
                  double stepUsed, std::size_t peakParticles, const std::vector<double>& e0,
                  const std::string& renderer, const std::vector<PassStats>& passes,
                  const std::string& wrote) {
  std::FILE* out = opt.summaryOut ? opt.summaryOut : stdout;
  std::fprintf(out, "partsim %s: %s, %d frames", opt.command.c_str(), spec.name.c_str(), frames);
  if (opt.render) std::fprintf(out, " at %dx%d", spec.render.width, spec.render.height);
  std::fprintf(out, " in %.2f s (%.1f frames/s)\n", wall, wall > 0 ? frames / wall : 0.0);
  std::fprintf(out, "  %-10s %8.3f s\n", "build", st.build);
  std::string method = spec.integrator;  // compare scenes: every lane's
  if (lanes.size() > 1) {
    method.clear();
    for (const auto& w : lanes)
      method += (method.empty() ? "" : " | ") + std::string(w->integrator->name());
  }
  if (lanes.front()->integrator->adaptive())
    std::fprintf(out,
                 "  %-10s %8.3f s   %lld accepted steps, smallest %.4g s, %s (tolerance %g), up to "
                 "%zu particles\n",
                 "simulate", st.simulate, lanes.front()->steps(), stepUsed, method.c_str(),
                 spec.tolerance, peakParticles);
  else
    std::fprintf(out, "  %-10s %8.3f s   %lld steps of %.4g s, %s, up to %zu particles\n",
                 "simulate", st.simulate, lanes.front()->steps(), stepUsed, method.c_str(),
                 peakParticles);
  if (opt.render) {
    std::fprintf(out, "  %-10s %8.3f s   %s\n", "render", st.render, renderer.c_str());
    std::fprintf(out, "  %-10s %8.3f s\n", "read-back", st.readback);
    // Only the passes the scene needed ran; each with its CPU time on the render thread
    // ("finish" is where llvmpipe rasterises everything).
    std::fprintf(out, "  passes    ");
    for (const auto& p : passes)
      if (p.frames > 0) std::fprintf(out, " %s %.3f s (%lld)", p.name.c_str(), p.seconds, p.frames);
    std::fprintf(out, "\n");
    if (opt.png)
      std::fprintf(out, "  %-10s %8.3f s   CPU time on worker threads, overlapped\n", "png",
                   pngSeconds);
    if (opt.video)
      std::fprintf(out, "  %-10s %8.3f s   libx264 %s CRF %d on its own thread, overlapped\n",
                   "encode", encodeSeconds, spec.video.preset.c_str(), spec.video.crf);
    std::fprintf(out, "  %-10s %8.3f s   main thread blocked on full PNG/video queues\n", "wait",
                 st.sinkWait);
  }
  if (!opt.tracePath.empty()) std::fprintf(out, "  %-10s %8.3f s\n", "trace", st.trace);
  for (std::size_t lane = 0; lane < lanes.size(); ++lane) {
    const World& world = *lanes[lane];
    if (lanes.size() > 1)
      std::fprintf(out, "  lane %zu: %s\n", lane, std::string(world.integrator->name()).c_str());
    std::fprintf(out, "  effects (time, count):");
    for (const auto& e : world.effectTimings()) {
      const char* unit = e.kind == "collider"     ? "contacts"
                         : e.kind == "emitter"    ? "emitted"
                         : e.kind == "integrator" ? "derivEvals"
                                                  : "calls";
      std::fprintf(out, "\n    %-10s %-18s %8.3f s  %lld %s", e.kind.c_str(), e.name.c_str(),
                   e.seconds, e.count, unit);
    }
    const double e1 = world.energy();
    std::fprintf(out, "\n  energy     %.6g J -> %.6g J", e0[lane], e1);
    if (world.emitters.empty() && std::abs(e0[lane]) > 0)
      std::fprintf(out, " (drift %+.3g %%)", 100.0 * (e1 - e0[lane]) / std::abs(e0[lane]));
    else if (!world.emitters.empty())
      std::fprintf(out, " (emitters add and remove particles: drift not meaningful)");
    std::fprintf(out, "\n");
  }
  if (!wrote.empty()) std::fprintf(out, "  wrote      %s\n", wrote.c_str());
  std::fflush(out);
}

}  // namespace

bool renderOverlap() {
  const char* env = std::getenv("PARTSIM_RENDER_OVERLAP");
  return env == nullptr || std::strcmp(env, "0") != 0;
}

int runPipeline(const SceneSpec& spec, const RunOptions& opt) {
  if (!opt.fromCache.empty()) return renderFromCache(spec, opt);
  const int last = checkFrameRange(spec.frameCount(), opt, "the scene");
  Stopwatch wall;
  StageTimes st;
  installInterruptHandlers();
  keepFreedMemory();  // frame buffers are reused, not re-faulted every frame

  // Outputs first: an unwritable folder fails before any work is done.
  std::unique_ptr<StagingDir> staging;
  std::string outDir;
  if (opt.render && (opt.png || opt.video)) {
    outDir =
        opt.outDir.empty() ? (std::filesystem::path("output") / spec.name).string() : opt.outDir;
    staging = std::make_unique<StagingDir>(outDir);
  }
  std::unique_ptr<TraceWriter> trace;
  if (!opt.tracePath.empty()) trace = std::make_unique<TraceWriter>(opt.tracePath);
  std::unique_ptr<FrameCacheWriter> cache;
  if (!opt.cacheDir.empty()) cache = openCacheWriter(spec, opt.cacheDir);

  Stopwatch sw;
  Lanes lanes = buildLanes(spec);
  std::unique_ptr<Renderer> renderer;
  std::unique_ptr<PngSink> png;
  std::unique_ptr<VideoSink> video;
  if (opt.render) {
    renderer = std::make_unique<Renderer>(spec.render, spec.camera);
    if (staging && opt.png) {
      const int workers = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
      png = std::make_unique<PngSink>(staging->path(), workers, 2 * workers);
    }
    if (staging && opt.video)
      video = std::make_unique<VideoSink>(staging->path() + "/" + spec.name + ".mp4",
                                          spec.render.width, spec.render.height, spec.fps,
                                          VideoOptions{spec.video.crf, spec.video.preset});
  }
  st.build = sw.seconds();

  const int frames = last + 1;  // simulated: up to the last frame asked for
  Progress progress(frames, opt.quiet);
  Frame frame;
  Image image;
  double stepUsed = 0.0;
  std::size_t peak = 0;
  std::vector<double> e0;
  for (const auto& w : lanes) {
    peak += w->particles.count();
    e0.push_back(w->energy());
  }
  Frame laneFrame;
  TraceRows rows;
  std::vector<FrameRetry> retries;  // --substep-on-instability

  // Overlap: frame k is submitted (Renderer::submit) and rasterised on llvmpipe's threads
  // while the main thread hands frame k-1's image to the sinks and simulates frame k+1; its
  // read-back waits until just before frame k+1 is submitted. PARTSIM_RENDER_OVERLAP=0 reads
  // every frame back right after submitting it (the serial order; for A/B runs).
  const bool overlap = renderOverlap();
  int submitted = -1;  // the frame submitted and not read back yet, or -1
  bool imageReady = false;
  int imageIndex = -1;  // the frame in `image`, read back and not yet handed to the sinks
  auto readSubmitted = [&] {
    sw.restart();
    renderer->waitSubmitted();
    st.render += sw.seconds();
    sw.restart();
    renderer->readback(image);
    st.readback += sw.seconds();
    imageReady = true;
    imageIndex = submitted;
    submitted = -1;
  };
  auto pushImage = [&] {
    sw.restart();
    if (video) video->push(image);
    if (png) png->push(imageIndex, std::move(image));
    st.sinkWait += sw.seconds();
    imageReady = false;
  };

  for (int k = 0; k < frames; ++k) {
    if (interrupted()) {
      progress.finish();
      std::fprintf(stderr, "partsim: interrupted at frame %d/%d; partial output removed\n", k,
                   frames);
      return 128 + interruptSignal();
    }
    sw.restart();
    if (k > 0) {
      for (std::size_t lane = 0; lane < lanes.size(); ++lane) {
        World& w = *lanes[lane];
        const double target = static_cast<double>(k) / spec.fps;
        if (opt.substepOnInstability) {  // retried frames: see retries (summary)
          const int halvings = w.advanceToRetrying(target, kMaxSubstepHalvings);
          if (halvings > 0) retries.push_back({k, static_cast<int>(lane), halvings});
          continue;
        }
        const double h = w.advanceTo(target);
        stepUsed = stepUsed > 0.0 ? std::min(stepUsed, h) : h;  // fixed steps: all equal
      }
    }
    std::size_t alive = 0;
    for (auto& w : lanes) {
      w->checkStable();
      alive += w->particles.count();
    }
    peak = std::max(peak, alive);
    st.simulate += sw.seconds();

    const bool drawn = k >= opt.firstFrame;  // --frames A:B: frames before A are only simulated
    if ((trace && drawn) || cache) {
      collectTraceRows(lanes, rows);
      if (trace && drawn)
        trace->write(rows.t, rows.count(), rows.ids.data(), rows.x.data(), rows.v.data());
    }
    if (renderer || cache) {
      sw.restart();
      fillLanesFrame(spec, lanes, frame, laneFrame);  // every frame: trails keep their history
      frame.index = k;
      st.render += sw.seconds();
      if (cache) cache->write(frame, rows);
    }
    if (renderer && drawn) {
      if (submitted >= 0) readSubmitted();  // frame k-1: the renderer is free for frame k
      sw.restart();
      renderer->submit(frame);
      st.render += sw.seconds();
      submitted = k;
      if (!overlap) readSubmitted();
      if (imageReady) pushImage();  // while frame k is rasterised
    }
    progress.update(k + 1);
  }
  if (submitted >= 0) readSubmitted();
  if (imageReady) pushImage();
  if (stepUsed == 0.0) stepUsed = (1.0 / spec.fps) / std::ceil((1.0 / spec.fps) / spec.dt - 1e-9);

  sw.restart();
  if (png) png->finish();
  if (video) video->finish();
  if (trace) {
    st.trace = trace->seconds();
    trace->finish();
  }
  st.sinkWait += sw.seconds();
  std::string wrote;
  if (cache) {
    cache->finish();
    wrote = cacheSummary(*cache, frames);
  }
  if (staging) {
    staging->publish(opt.partial ? StagingDir::Publish::kKeepOthers
                                 : StagingDir::Publish::kReplaceFrames);
    wrote += (wrote.empty() ? "" : ", ") + outDir + "/";
    if (png) wrote += " (" + framesWritten(opt, frames) + ")";
    if (video) wrote += " " + spec.name + ".mp4";
  }
  if (!opt.tracePath.empty()) wrote += (wrote.empty() ? "" : ", ") + opt.tracePath;
  progress.finish();
  printSummary(spec, opt, lanes, frames, wall.seconds(), st, png ? png->encodeSeconds() : 0.0,
               video ? video->encodeSeconds() : 0.0, stepUsed, peak, e0,
               renderer ? renderer->description() : std::string(),
               renderer ? renderer->passStats() : std::vector<PassStats>(), wrote);
  if (opt.substepOnInstability) printRetries(opt, retries, lanes.size() > 1);
  return kExitOk;
}

}  // namespace partsim
