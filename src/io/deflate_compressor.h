// deflate_compressor.h — this thread's libdeflate compressor at a given level, allocated on
// first use and kept (libdeflate compressors are not thread-safe, and allocating one costs
// more than a small frame's compression). nullptr when out of memory.
#pragma once

#include <libdeflate.h>

namespace partsim {

inline libdeflate_compressor* deflateCompressorFor(int level) {
  struct Slot {
    int level = -1;
    libdeflate_compressor* c = nullptr;
    ~Slot() { libdeflate_free_compressor(c); }
  };
  thread_local Slot slot;
  if (slot.c == nullptr || slot.level != level) {
    libdeflate_free_compressor(slot.c);
    slot.c = libdeflate_alloc_compressor(level);
    slot.level = slot.c ? level : -1;
  }
  return slot.c;
}

}  // namespace partsim
