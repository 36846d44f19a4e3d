// interrupt.h — Ctrl-C / SIGTERM: the handler only sets a flag (a StopFlag, core/stop_flag.h);
// the frame loop (app/frame_loop.h), the scene study's runs and gallery's scene loop check it
// between frames, and the worlds poll it inside a frame (every step, the world build, pairwise
// attraction, CG iterations) and throw InterruptedError. Either way the run unwinds, so every
// sink's destructor removes its temporary files.
#pragma once

#include "core/stop_flag.h"

namespace partsim {

void installInterruptHandlers();
bool interrupted();
int interruptSignal();  // the signal received, 0 if none
// The flag the handlers set, to hand to the worlds (buildLanes, World::setStopFlag).
const StopFlag& interruptFlag();

}  // namespace partsim
