// malloc_policy.h — glibc settings for a render run: keep freed memory for reuse instead of
// handing it back to the kernel. A run allocates and frees frame-sized buffers (3.7 MB at
// 1280x720) for every frame on several threads; by default glibc serves each from a fresh
// mmap and unmaps it on free, so every frame pays its page faults again (measured in
// bench/bench_png: a 2.7 MB output buffer cost ~8 ms of faults per frame on this machine).
#pragma once

namespace partsim {

// Sets M_MMAP_THRESHOLD to 32 MiB (glibc's maximum; larger blocks still get their own
// mapping) and M_TRIM_THRESHOLD to 1 GiB (see PLATFORM.md: llvmpipe's scratch memory). Call
// once, before the threads start. PARTSIM_MALLOC_DEFAULTS=1 in the environment skips it (to
// measure what it is worth).
void keepFreedMemory();

}  // namespace partsim
