// frame_loop.h — the one frame loop of `render`, `render --from-cache`, `compare` and
// `assemble`: for each frame, stop if Ctrl-C/SIGTERM arrived (app/interrupt.h), then the
// command's three stages in order, then the progress line. A stage that sees the interrupt
// itself (a World polls the flag after every step) throws InterruptedError: the same stop.
//
//   advance(k)  bring frame k's state: simulate to t = k/fps, or read it (cache, PNG)
//   draw(k)     make its picture: renderer (frame k in flight), tiles and labels
//   write(k)    hand it to the sinks: trace, frame cache, CSV, PNG, MP4
//
// A stage that fails throws; the loop does not catch, so the caller's sinks are destroyed
// unfinished and remove their partial output, as they do after an interrupt.
#pragma once

#include "app/progress.h"

namespace partsim {

class FrameStages {
 public:
  virtual ~FrameStages() = default;
  virtual void advance(int k) = 0;
  virtual void draw(int /*k*/) {}
  virtual void write(int /*k*/) {}
};

struct FrameLoop {
  int first = 0, last = -1;  // the frames run, inclusive; progress counts from `first`
  int total = -1;            // the interrupt message says "frame k/total"; -1: "frame k"
  const char* left = "partial output removed";  // what the message says became of the output
};

// Runs loop.first..loop.last through `stages`. Returns kExitOk, or 128 + the signal when
// interrupted (the progress line cleared and "partsim: interrupted at frame ..." on stderr).
int runFrameLoop(const FrameLoop& loop, Progress& progress, FrameStages& stages);

}  // namespace partsim
