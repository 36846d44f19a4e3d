// malloc_policy.h — glibc settings for a process that renders: keep freed memory for reuse
// instead of handing it back to the kernel. The one place partsim sets them; called by the
// GL context (every renderer user: render, compare, gallery, tests) and by the pipeline.
//
// Why: llvmpipe frees and re-allocates its per-frame scratch memory, and a render run
// allocates and frees frame-sized buffers (3.7 MB at 1280x720) every frame on several
// threads. By default glibc returns the scratch memory to the OS, and setting
// M_TRIM_THRESHOLD alone also freezes the mmap threshold at 128 KiB, so every frame buffer
// comes from a fresh mmap: either way each frame pays its page faults again. Neither setting
// changes a pixel. (measurements: docs/notes-render-io.md#malloc_policyh)
#pragma once

#include <malloc.h>

#include <cstdlib>
#include <cstring>
#include <mutex>

namespace partsim {

// Sets M_TRIM_THRESHOLD to 1 GiB and M_MMAP_THRESHOLD to 32 MiB (glibc's maximum; larger
// blocks still get their own mapping), once per process. PARTSIM_MALLOC_DEFAULTS=1 in the
// environment skips the mmap threshold (to measure what it is worth).
inline void keepFreedMemory() {
  static std::once_flag once;
  std::call_once(once, [] {
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
    const char* off = std::getenv("PARTSIM_MALLOC_DEFAULTS");
    if (off != nullptr && std::strcmp(off, "1") == 0) return;
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
  });
}

}  // namespace partsim
