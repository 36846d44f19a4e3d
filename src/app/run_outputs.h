// run_outputs.h — what `render` and `render --from-cache` write, opened and finished in one
// place: the output folder (staged: published only when the run succeeds), the trace, the
// frame cache (`simulate --cache`), the renderer and the PNG and MP4 sinks, with frame k
// rasterised while frame k-1 goes to the sinks (FramesInFlight). Also the PNG and MP4 sinks
// of `compare`, and the summary lines these runs share.
#pragma once

#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/pipeline.h"
#include "app/video_fit.h"
#include "core/frame_state.h"
#include "core/image.h"
#include "io/video_sink.h"
#include "render/image_average.h"

namespace partsim {

struct Frame;
class FrameCacheWriter;
class FrameOverlay;
class GifSink;
class PngSink;
class Renderer;
class StagingDir;
class TraceWriter;

// Whether render loops overlap frame k's rasterisation with handing frame k-1 to the sinks
// (Renderer::submit); PARTSIM_RENDER_OVERLAP=0 turns it off (the serial order, for A/B runs).
bool renderOverlap();

// The render loops' one frame in flight: frame k is submitted and rasterised on llvmpipe's
// threads while the caller hands frame k-1's image to the sinks and prepares frame k+1;
// frame k is read back just before frame k+1 is submitted. Serial (read back right after
// the submit) when renderOverlap() is false. With an `overlay` (app/overlay.h), it is drawn on
// each image after its read-back, before the sinks.
class FramesInFlight {
 public:
  FramesInFlight(Renderer& renderer, VideoSink* video, PngSink* png, GifSink* gif = nullptr,
                 const FrameOverlay* overlay = nullptr);
  void submit(const Frame& frame, int index);
  // Motion blur: renders `subFrames` and then `frame` one after the other (no overlap), each
  // after setCamera(frame) (a moving camera: its place at the sub-frame's time), and hands
  // their mean (render/image_average.h) to the sinks as frame `index`.
  void submitAveraged(const std::vector<Frame>& subFrames, const Frame& frame, int index,
                      const std::function<void(const Frame&)>& setCamera);
  void finish();  // reads back the last frame and hands it to the sinks
  double render = 0.0, readback = 0.0, sinkWait = 0.0;  // seconds spent in each

 private:
  void readSubmitted();
  void pushImage();
  Renderer& renderer_;
  VideoSink* video_;
  PngSink* png_;
  GifSink* gif_;
  const FrameOverlay* overlay_;
  const bool overlap_;
  Image image_;
  Image subImage_;        // motion blur: the sub-frame just read back
  ImageAverage average_;  // motion blur: the sub-frames of one output frame
  int submitted_ = -1;    // submitted and not read back yet, or -1
  int imageIndex_ = -1;   // the frame in image_, not yet handed to the sinks, or -1
};

// The PNG sink of every render: one worker per hardware thread, twice as many queued.
std::unique_ptr<PngSink> openPngSink(const std::string& dir);
// The encoder settings of the scene's [video] table.
VideoOptions videoOptionsOf(const SceneSpec& spec);
// The MP4 sink: width x height at the scene's fps and [video] settings.
std::unique_ptr<VideoSink> openVideoSink(const std::string& path, int width, int height,
                                         const SceneSpec& spec);

// Seconds per stage, for the summary (each run fills the stages it has).
struct StageTimes {
  double verify = 0, build = 0, simulate = 0, read = 0, render = 0, readback = 0, sinkWait = 0,
         trace = 0;
};

// The outputs of one run, in the order they are opened. Destroyed before finish(), every
// one removes what it wrote (staging folder, temporary trace, cache and video files).
class RunOutputs {
 public:
  RunOutputs();
  ~RunOutputs();
  RunOutputs(const RunOutputs&) = delete;
  RunOutputs& operator=(const RunOutputs&) = delete;

  // Before any work, so that an unwritable path fails at once: the staged output folder
  // (a render that writes PNG or MP4), the trace (--trace), the frame cache (--cache).
  void openFiles(const SceneSpec& spec, const RunOptions& opt);
  // The renderer (when `withRenderer`) and, with the output folder, the PNG and MP4 sinks.
  void openRenderer(const SceneSpec& spec, const RunOptions& opt, bool withRenderer);

  bool hasFolder() const { return staging_ != nullptr; }
  bool rendering() const { return renderer_ != nullptr; }
  bool tracing() const { return trace_ != nullptr; }
  FrameCacheWriter* cache() { return cache_.get(); }
  void submit(const Frame& frame, int index);  // to the renderer: frame `index` in flight
  // Motion blur: frame `index` as the mean of the sub-frames and the frame (FramesInFlight).
  void submitAveraged(const std::vector<Frame>& subFrames, const Frame& frame, int index);
  void writeTrace(const TraceRows& rows);

  // Drains the frame in flight and the sinks, publishes the output folder; adds the stage
  // times to `st` and returns the summary's "wrote" text. `frames`: the run's frame count.
  std::string finish(const SceneSpec& spec, const RunOptions& opt, int frames, StageTimes& st);

  // The summary lines of the picture side (render .. wait) and of the trace.
  void printOutputLines(std::FILE* out, const StageTimes& st) const;

 private:
  // A moving camera aimed at its place at f's time; `own`: f is frame `index` itself, whose
  // view the overlay's lane labels follow (not one of its motion-blur sub-frames).
  void aimCamera(const Frame& f, int index, bool own);

  std::string outDir_;
  std::unique_ptr<StagingDir> staging_;
  std::unique_ptr<TraceWriter> trace_;
  std::unique_ptr<FrameCacheWriter> cache_;
  std::unique_ptr<Renderer> renderer_;
  std::unique_ptr<PngSink> png_;
  std::unique_ptr<VideoSink> video_;
  std::unique_ptr<GifSink> gif_;
  std::unique_ptr<FrameOverlay> overlay_;  // null unless the scene or flags ask for one
  std::optional<FramesInFlight> inFlight_;
  const CameraSpec* movingCamera_ = nullptr;  // the scene's camera when it moves
  // [video] max_size without PNG output: the frames are staged here for a re-encode, then
  // removed ("" when not needed).
  std::string fitFramesDir_;
  SizeReport size_;
  void fitVideo(const SceneSpec& spec, int frames);
};

// The summary's "size" line of a run with a size limit (nothing without one).
void printSizeLine(std::FILE* out, const SizeReport& r);

// Where a run's closing summary goes: opt.summaryOut, else stdout.
std::FILE* summaryFile(const RunOptions& opt);
// The summary lines of the PNG and MP4 sinks and of the wait for them (either may be null).
void printSinkLines(std::FILE* out, const PngSink* png, const VideoSink* video, double sinkWait);

}  // namespace partsim
