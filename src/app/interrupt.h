// interrupt.h — Ctrl-C / SIGTERM: the handler only sets a flag; the frame loop
// (app/frame_loop.h), the scene study's runs and gallery's scene loop check it and unwind,
// so every sink's destructor removes its temporary files.
#pragma once

namespace partsim {

void installInterruptHandlers();
bool interrupted();
int interruptSignal();  // the signal received, 0 if none

}  // namespace partsim
