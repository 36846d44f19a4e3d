// gif_sink.h — an animated GIF of a render (`render --gif`), for slides and web pages, made
// in-process with FFmpeg's libraries as `ffmpeg -vf "fps,scale,palettegen,paletteuse"` would:
//   1. every `step`-th frame is kept, step = ceil(fps / maxFps), so the GIF runs at fps/step
//      (30 fps -> 15, 60 -> 15, 24 -> 12) in real time;
//   2. scaled to `width` pixels wide (never wider than the frame; height in proportion;
//      Lanczos);
//   3. one palette of 256 colours for the whole clip (libavfilter's palettegen over every
//      kept frame, stats_mode=full), applied with Sierra-2-4A error diffusion (paletteuse);
//   4. encoded with libavcodec's GIF encoder (LZW; unchanged pixels transparent) and muxed
//      looping forever.
// One palette per clip means palettegen needs every frame before the first is written, so
// the scaled frames stay in memory until finish(): width × height × 4 bytes per kept frame
// (480 × 270: 0.5 MB; 300 kept frames: 156 MB), counted by the memory estimate.
// Written under a temporary name and renamed by finish(); destroyed without finish(), the
// temporary file is removed. Deterministic (the filter graph runs on one thread). Errors: a
// RunError naming the file and the libav call.
#pragma once

#include <memory>
#include <string>

#include "core/image.h"

namespace partsim {

struct GifOptions {
  int width = 480;  // pixels; the frame's width when that is smaller
  int maxFps = 15;  // the GIF's rate is fps / ceil(fps / maxFps)
};

// The GIF's size and frame step for frames of width × height at fps (see above).
struct GifShape {
  int width = 0, height = 0, step = 1;
};
GifShape gifShape(int width, int height, int fps, const GifOptions& options);

class GifSink {
 public:
  GifSink(std::string path, int width, int height, int fps, GifOptions options = {});
  ~GifSink();
  GifSink(const GifSink&) = delete;
  GifSink& operator=(const GifSink&) = delete;

  void push(const Image& frame);  // frame k of the render (every step-th is kept)
  void finish();                  // palette, encode, mux, rename; RunError if no frame came
  const GifShape& shape() const;
  double fps() const;  // the GIF's rate: the frames' fps / shape().step
  int framesKept() const;
  double seconds() const;  // time spent in push() and finish()

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace partsim
