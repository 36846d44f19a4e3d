// video_sink.h — encodes frames to an H.264 / yuv420p MP4 in-process with FFmpeg's
// libraries (libavformat/libavcodec/libswscale), on its own thread behind a bounded
// queue. The file is written under a temporary name, with the moov atom moved to the
// front (faststart, plays in a browser while loading), and renamed by finish().
// Odd widths/heights are padded by one pixel (edge repeated): yuv420p needs even sizes.
//
// Details:
// - Encoder: libx264 (falls back to any H.264 encoder, without CRF/preset), yuv420p (or
//   yuv444p with VideoOptions::chroma444),
//   time base 1/fps, tagged BT.709 (primaries, transfer, matrix) with limited ("tv")
//   range; the RGB->YUV conversion uses the same BT.709 limited-range matrix.
// - Threads: x264 left to itself picks its thread count from the CPUs the process may run
//   on (1.5 x cores), and its output depends on that count; so the count is fixed
//   (VideoOptions::threads frame threads, lookaheadThreads lookahead threads, no sliced
//   threads) and the same frames give the same bytes on any machine and allocation with the
//   same libx264 (x264's default "deterministic" mode makes a given count repeatable).
// - Padding: a W x H frame with odd W (or H) is encoded as W+1 (or H+1): the last column
//   (row) is repeated. The file's size is the padded size; no crop is signalled.
// - Temporary file: "<path>.<pid>-<n>.tmp" in the same folder, muxed as "mp4" whatever
//   the name; finish() renames it to `path`. The destructor without a successful
//   finish() removes it (and never creates `path`).
// - The queue holds at most 4 frames; push() blocks while it is full. push(const Image&) copies
//   the frame; push(Image&&) takes it and, once encoded, keeps it as the one spare that
//   takeSpare() hands back, so a render loop reads its next frame into it instead of copying
//   (3.7 MB a frame at 1280x720) or allocating.
// - Errors: every libav failure is a RunError naming the file, the call that failed and
//   libav's message. An error on the encoder thread is rethrown by the next push() and
//   by finish(). Invalid width/height/fps are an InputError.
// - libav's log level is set to AV_LOG_ERROR (process-wide) so x264's and the muxer's
//   info lines do not reach stderr.
#pragma once

#include <memory>
#include <string>

#include "core/image.h"

namespace partsim {

struct VideoOptions {
  int crf = 20;                     // x264 constant rate factor (lower = better)
  std::string preset = "veryfast";  // x264 preset
  // yuv444p instead of yuv420p: colour at full resolution (thin coloured lines in small frames
  // keep their colour), x264's High 4:4:4 profile, which browsers and phones often cannot play.
  bool chroma444 = false;
  // Fixed, whatever the CPU count (see "Threads" above). 3 frame threads is what x264 chose by
  // itself on 2 cores, so MP4s made before the count was fixed, there, keep their bytes.
  int threads = 3;           // x264 frame threads (threads=)
  int lookaheadThreads = 1;  // x264 lookahead threads (lookahead_threads=)
};

// "libx264 veryfast CRF 20 (yuv444p when chroma444), threads=3 lookahead_threads=1
// sliced_threads=0": the settings of the summaries, named as x264 writes them into the stream's
// options SEI.
std::string videoSettingsText(const VideoOptions& options);

class VideoSink {
 public:
  VideoSink(std::string path, int width, int height, int fps, VideoOptions options = {});
  ~VideoSink();  // if finish() was not called, removes the temporary file
  VideoSink(const VideoSink&) = delete;
  VideoSink& operator=(const VideoSink&) = delete;

  void push(const Image& frame);  // copies; blocks while the queue is full. Must be width x height.
  // The same without the copy: the sink takes the image's pixels (`frame` is left empty).
  // Once encoded, the image is kept as the sink's one spare for takeSpare().
  void push(Image&& frame);
  // Moves an image the encoder has finished with (one pushed by move, width x height, its
  // pixels those of an old frame) into `out` and returns true; false when there is none, `out`
  // untouched. A caller that overwrites every pixel (a read-back) saves allocating a frame.
  bool takeSpare(Image& out);
  void finish();                        // flushes the encoder, writes the trailer, renames;
                                        // RunError (and no file) if no frame was pushed
  double encodeSeconds() const;         // time spent converting + encoding + muxing
  const VideoOptions& options() const;  // the encoder settings it was opened with

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// What a video file holds, decoded with the same libraries (for tests and `partsim check`).
struct VideoInfo {
  std::string codec;        // e.g. "h264"
  std::string pixelFormat;  // e.g. "yuv420p"
  int width = 0, height = 0;
  int frames = 0;          // decoded frame count
  double fps = 0.0;        // average frame rate of the stream
  bool faststart = false;  // moov atom before mdat
  std::string colorSpace;  // matrix tag, e.g. "bt709" ("unknown" when untagged)
  std::string colorRange;  // "tv" (limited), "pc" (full) or "unknown"
};
// Opens `path`, decodes every frame to count them and, when decodeFrameIndex >= 0, converts
// that frame (0-based, display order) to RGBA into *decoded (frame's own width x height).
// Throws InputError naming the path when the file cannot be read or decoded, or when
// decodeFrameIndex is not below the frame count.
VideoInfo probeVideo(const std::string& path, int decodeFrameIndex = -1, Image* decoded = nullptr);

}  // namespace partsim
