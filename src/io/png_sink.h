// png_sink.h — writes numbered frames (frame_00000.png, ...) on worker threads so
// PNG encoding overlaps rendering. The queue is bounded (push blocks when full), and
// files are published in frame order. finish() waits and rethrows a worker's error.
//
// Ordering guarantee: images are published (renamed from their temporary names to
// frame_NNNNN.png) in the order they were pushed — frame order when frames are pushed in
// order, as the renderer does. A worker that finishes image k+1 before image k leaves it
// under its temporary name and whichever worker publishes k publishes k+1 right after,
// so no worker waits for another. When frame_NNNNN.png exists, every frame pushed before
// it exists too.
//
// Errors: the first error (e.g. the folder vanished) stops the sink: what was queued is
// dropped, later push() calls throw it at once, and finish() throws it (every time).
// Destroying the sink without finish() discards the queue, lets the workers stop after
// their current image and removes every temporary file; published frames stay.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "core/image.h"

namespace partsim {

class PngSink {
 public:
  // dir must exist (InputError otherwise). workers >= 1 and maxQueued >= 1 (smaller values
  // count as 1). maxQueued: images waiting for a worker before push blocks; the images in
  // memory are at most maxQueued + workers.
  PngSink(std::string dir, int workers, int maxQueued);
  ~PngSink();  // joins workers; if finish() was not called, discards what was queued
  PngSink(const PngSink&) = delete;
  PngSink& operator=(const PngSink&) = delete;

  void push(int frameIndex, Image image);        // takes ownership
  void finish();                                 // waits for all; throws the first worker error
  double encodeSeconds() const;                  // summed over workers (CPU-seconds of PNG work)
  static std::string frameName(int frameIndex);  // "frame_00042.png"

  // Called right after each file is published, in publication order, on a worker thread,
  // with no lock held that push() needs (a slow observer delays publication, not pushing).
  // An exception it throws counts as a worker error. Set it before the first push.
  using PublishObserver = std::function<void(int frameIndex, const std::string& path)>;
  void setPublishObserver(PublishObserver observer);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace partsim
