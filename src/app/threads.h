// threads.h — how many threads the simulation uses (`--threads N` on render, simulate and
// gallery; else the PARTSIM_THREADS environment variable; else the default below), and the
// testing knob PARTSIM_PARALLEL_GRAIN. The count never changes a result (core/parallel.h).
#pragma once

namespace partsim {

// The default: min(2, hardware threads). See README "Threads".
int defaultSimThreads();

// Sets the simulation's thread pool: `flag` > 0 when --threads was given, 0 when not.
// A bad PARTSIM_THREADS or PARTSIM_PARALLEL_GRAIN is an InputError naming it (exit 2).
// Returns the thread count in use.
int configureSimThreads(int flag);

}  // namespace partsim
