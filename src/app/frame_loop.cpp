#include "app/frame_loop.h"

#include <cstdio>

#include "app/interrupt.h"
#include "core/error.h"

namespace partsim {

namespace {

int stopInterrupted(const FrameLoop& loop, int k, Progress& progress) {
  progress.finish();
  if (loop.total >= 0)
    std::fprintf(stderr, "partsim: interrupted at frame %d/%d; %s\n", k, loop.total, loop.left);
  else
    std::fprintf(stderr, "partsim: interrupted at frame %d; %s\n", k, loop.left);
  return 128 + interruptSignal();
}

}  // namespace

int runFrameLoop(const FrameLoop& loop, Progress& progress, FrameStages& stages) {
  for (int k = loop.first; k <= loop.last; ++k) {
    if (interrupted()) return stopInterrupted(loop, k, progress);
    try {
      stages.advance(k);
      stages.draw(k);
      stages.write(k);
    } catch (const InterruptedError&) {  // inside the frame: a World polls the same flag
      return stopInterrupted(loop, k, progress);
    }
    progress.update(k - loop.first + 1);
  }
  return kExitOk;
}

}  // namespace partsim
