// interrupt.h — Ctrl-C / SIGTERM: the handler only sets a flag; the frame loop checks it
// and unwinds, so every sink's destructor removes its temporary files.
#pragma once

namespace partsim {

void installInterruptHandlers();
bool interrupted();
int interruptSignal();  // the signal received, 0 if none

}  // namespace partsim
