#include "app/run_outputs.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <thread>

#include "app/cache_commands.h"
#include "app/overlay.h"
#include "app/video_fit.h"
#include "core/stopwatch.h"
#include "io/frame_cache.h"
#include "io/gif_sink.h"
#include "io/png_sink.h"
#include "io/staging_dir.h"
#include "io/trace.h"
#include "io/video_sink.h"
#include "render/camera.h"
#include "render/renderer.h"

namespace partsim {

// ---- the frame in flight ------------------------------------------------------------------

bool renderOverlap() {
  const char* env = std::getenv("PARTSIM_RENDER_OVERLAP");
  return env == nullptr || std::strcmp(env, "0") != 0;
}

FramesInFlight::FramesInFlight(Renderer& renderer, VideoSink* video, PngSink* png, GifSink* gif,
                               const FrameOverlay* overlay)
    : renderer_(renderer),
      video_(video),
      png_(png),
      gif_(gif),
      overlay_(overlay),
      overlap_(renderOverlap()) {}

void FramesInFlight::readSubmitted() {
  Stopwatch sw;
  renderer_.waitSubmitted();
  render += sw.seconds();
  sw.restart();
  renderer_.readback(image_);
  readback += sw.seconds();
  imageIndex_ = submitted_;
  submitted_ = -1;
}

void FramesInFlight::pushImage() {
  if (overlay_) {
    Stopwatch ow;
    overlay_->draw(image_, imageIndex_);
    readback += ow.seconds();  // the summary counts it with the read-back
  }
  Stopwatch sw;
  if (video_ && !gif_ && !png_) {
    // The video is the image's only sink: it takes the image, and the next frame is read back
    // into the spare the encoder is done with (when it has one), not into a new image.
    video_->push(std::move(image_));
    video_->takeSpare(image_);
  } else {
    if (video_) video_->push(image_);
    if (gif_) gif_->push(image_);
    if (png_) png_->push(imageIndex_, std::move(image_));
  }
  sinkWait += sw.seconds();
  imageIndex_ = -1;
}

void FramesInFlight::submit(const Frame& frame, int index) {
  if (submitted_ >= 0) readSubmitted();  // frame k-1: the renderer is free for frame k
  Stopwatch sw;
  renderer_.submit(frame);
  render += sw.seconds();
  submitted_ = index;
  if (!overlap_) readSubmitted();
  if (imageIndex_ >= 0) pushImage();  // while frame k is rasterised
}

void FramesInFlight::submitAveraged(const std::vector<Frame>& subFrames, const Frame& frame,
                                    int index, const std::function<void(const Frame&)>& setCamera) {
  if (submitted_ >= 0) readSubmitted();  // frame k-1 first: the renderer draws only these now
  if (imageIndex_ >= 0) pushImage();
  average_.clear();
  auto add = [&](const Frame& f) {
    Stopwatch sw;
    setCamera(f);
    renderer_.render(f);
    render += sw.seconds();
    sw.restart();
    renderer_.readback(subImage_);
    readback += sw.seconds();
    average_.add(subImage_);
  };
  for (const Frame& f : subFrames) add(f);
  add(frame);
  average_.result(image_);
  imageIndex_ = index;
  pushImage();
}

void FramesInFlight::finish() {
  if (submitted_ >= 0) readSubmitted();
  if (imageIndex_ >= 0) pushImage();
}

// ---- sinks ----------------------------------------------------------------------------------

std::unique_ptr<PngSink> openPngSink(const std::string& dir) {
  const int workers = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return std::make_unique<PngSink>(dir, workers, 2 * workers);
}

VideoOptions videoOptionsOf(const SceneSpec& spec) {
  VideoOptions o;
  o.crf = spec.video.crf;
  o.preset = spec.video.preset;
  o.chroma444 = spec.video.chroma444;
  return o;
}

std::unique_ptr<VideoSink> openVideoSink(const std::string& path, int width, int height,
                                         const SceneSpec& spec) {
  return std::make_unique<VideoSink>(path, width, height, spec.fps, videoOptionsOf(spec));
}

// ---- the outputs of a run -----------------------------------------------------------------

RunOutputs::RunOutputs() = default;
RunOutputs::~RunOutputs() = default;

void RunOutputs::openFiles(const SceneSpec& spec, const RunOptions& opt) {
  if (opt.render && (opt.png || opt.video)) {
    outDir_ =
        opt.outDir.empty() ? (std::filesystem::path("output") / spec.name).string() : opt.outDir;
    staging_ = std::make_unique<StagingDir>(outDir_);
  }
  if (!opt.tracePath.empty()) trace_ = std::make_unique<TraceWriter>(opt.tracePath);
  if (!opt.cacheDir.empty()) cache_ = openCacheWriter(spec, opt.cacheDir);
}

void RunOutputs::openRenderer(const SceneSpec& spec, const RunOptions& opt, bool withRenderer) {
  if (withRenderer) renderer_ = std::make_unique<Renderer>(spec.render, spec.camera);
  if (withRenderer && spec.camera.moves()) movingCamera_ = &spec.camera;
  if (staging_ && opt.png) png_ = openPngSink(staging_->path());
  if (staging_ && opt.video)
    video_ = openVideoSink(staging_->path() + "/" + spec.name + ".mp4", spec.render.width,
                           spec.render.height, spec);
  if (video_ && spec.video.maxBytes > 0 && !png_) {  // the fit re-encodes from PNG frames
    fitFramesDir_ = staging_->path() + "/fit-frames";
    std::filesystem::create_directory(fitFramesDir_);
    png_ = openPngSink(fitFramesDir_);
  }
  if (staging_ && opt.gif)
    gif_ = std::make_unique<GifSink>(staging_->path() + "/" + spec.name + ".gif", spec.render.width,
                                     spec.render.height, spec.fps);
  if (renderer_) overlay_ = FrameOverlay::make(spec);
  if (renderer_)
    inFlight_.emplace(*renderer_, video_.get(), png_.get(), gif_.get(), overlay_.get());
}

void RunOutputs::submit(const Frame& frame, int index) {
  if (!inFlight_) return;
  aimCamera(frame, index, true);
  inFlight_->submit(frame, index);
}

void RunOutputs::aimCamera(const Frame& f, int index, bool own) {
  if (!movingCamera_) return;
  const CameraSpec camera = cameraFor(*movingCamera_, f);
  renderer_->setCamera(camera);
  if (overlay_ && own) overlay_->noteCamera(index, camera);
}

void RunOutputs::submitAveraged(const std::vector<Frame>& subFrames, const Frame& frame,
                                int index) {
  inFlight_->submitAveraged(subFrames, frame, index, [this, &frame, index](const Frame& f) {
    aimCamera(f, index, &f == &frame);
  });
}

void RunOutputs::writeTrace(const TraceRows& rows) {
  trace_->write(rows.t, rows.count(), rows.ids.data(), rows.x.data(), rows.v.data());
}

std::string RunOutputs::finish(const SceneSpec& spec, const RunOptions& opt, int frames,
                               StageTimes& st) {
  if (inFlight_) {
    inFlight_->finish();
    st.render += inFlight_->render;
    st.readback += inFlight_->readback;
    st.sinkWait += inFlight_->sinkWait;
  }
  Stopwatch sw;
  if (png_) png_->finish();
  if (video_) video_->finish();
  if (gif_) gif_->finish();
  if (video_ && spec.video.maxBytes > 0) fitVideo(spec, frames);
  if (trace_) {
    st.trace = trace_->seconds();
    trace_->finish();
  }
  st.sinkWait += sw.seconds();
  std::string wrote;
  if (cache_) {
    cache_->finish();
    wrote = cacheSummary(*cache_, frames);
  }
  if (staging_) {
    staging_->publish(opt.partial ? StagingDir::Publish::kKeepOthers
                                  : StagingDir::Publish::kReplaceFrames);
    wrote += (wrote.empty() ? "" : ", ") + outDir_ + "/";
    if (png_ && fitFramesDir_.empty()) wrote += " (" + framesWritten(opt, frames) + ")";
    if (video_) wrote += " " + spec.name + ".mp4";
    if (gif_) wrote += " " + spec.name + ".gif";
  }
  if (!opt.tracePath.empty()) wrote += (wrote.empty() ? "" : ", ") + opt.tracePath;
  return wrote;
}

// [video] max_size: the MP4 as encoded if it fits, else encoded again from the PNG frames at
// the lowest CRF that fits (app/video_fit.h); the staged frames of a run without PNG output
// are removed.
void RunOutputs::fitVideo(const SceneSpec& spec, int frames) {
  size_ = fitIfLarger({.framesDir = fitFramesDir_.empty() ? staging_->path() : fitFramesDir_,
                       .frames = frames,
                       .fps = spec.fps,
                       .path = staging_->path() + "/" + spec.name + ".mp4",
                       .shownPath = outDir_ + "/" + spec.name + ".mp4",
                       .video = videoOptionsOf(spec),
                       .maxBytes = spec.video.maxBytes,
                       .firstBytes = 0,
                       .quiet = false});
  if (!fitFramesDir_.empty()) std::filesystem::remove_all(fitFramesDir_);
}

// ---- summary lines --------------------------------------------------------------------------

std::FILE* summaryFile(const RunOptions& opt) { return opt.summaryOut ? opt.summaryOut : stdout; }

void printSinkLines(std::FILE* out, const PngSink* png, const VideoSink* video, double sinkWait) {
  if (png)
    std::fprintf(out, "  %-10s %8.3f s   CPU time on worker threads, overlapped\n", "png",
                 png->encodeSeconds());
  if (video)
    std::fprintf(out, "  %-10s %8.3f s   %s, on its own thread, overlapped\n", "encode",
                 video->encodeSeconds(), videoSettingsText(video->options()).c_str());
  std::fprintf(out, "  %-10s %8.3f s   main thread blocked on full PNG/video queues\n", "wait",
               sinkWait);
}

// "size  4.87 MB <= 5.00 MB at CRF 27 (asked 20; 3 encodes, 21.4 s)".
void printSizeLine(std::FILE* out, const SizeReport& r) {
  if (r.limit == 0) return;
  std::fprintf(out, "  %-10s %s <= %s at CRF %d", "size", decimalBytes(r.bytes).c_str(),
               decimalBytes(r.limit).c_str(), r.crf);
  if (r.encodes > 0)
    std::fprintf(out, " (CRF %d did not fit; %d more encodes, %.1f s)", r.askedCrf, r.encodes,
                 r.seconds);
  std::fprintf(out, "\n");
}

void RunOutputs::printOutputLines(std::FILE* out, const StageTimes& st) const {
  if (renderer_) {
    std::fprintf(out, "  %-10s %8.3f s   %s\n", "render", st.render,
                 renderer_->description().c_str());
    std::fprintf(out, "  %-10s %8.3f s\n", "read-back", st.readback);
    // Only the passes the scene needed ran; each with its CPU time on the render thread
    // ("finish" is where llvmpipe rasterises everything).
    std::fprintf(out, "  passes    ");
    for (const auto& p : renderer_->passStats())
      if (p.frames > 0) std::fprintf(out, " %s %.3f s (%lld)", p.name.c_str(), p.seconds, p.frames);
    std::fprintf(out, "\n");
    printSinkLines(out, fitFramesDir_.empty() ? png_.get() : nullptr, video_.get(), st.sinkWait);
    if (gif_)
      std::fprintf(out, "  %-10s %8.3f s   %d frames at %dx%d, %g fps, one palette (libavfilter)\n",
                   "gif", gif_->seconds(), gif_->framesKept(), gif_->shape().width,
                   gif_->shape().height, gif_->fps());
    printSizeLine(out, size_);
  }
  if (trace_) std::fprintf(out, "  %-10s %8.3f s\n", "trace", st.trace);
}

}  // namespace partsim
