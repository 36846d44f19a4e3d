#include "app/malloc_policy.h"

#include <malloc.h>

#include <cstdlib>
#include <cstring>

namespace partsim {

void keepFreedMemory() {
  const char* off = std::getenv("PARTSIM_MALLOC_DEFAULTS");
  if (off != nullptr && std::strcmp(off, "1") == 0) return;
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
}

}  // namespace partsim
