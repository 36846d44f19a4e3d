#include "app/threads.h"

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <string>
#include <thread>

#include "core/error.h"
#include "core/parallel.h"

namespace partsim {

namespace {

// The value of environment variable `name` as an integer in [lo, hi]; `fallback` if unset.
long envInteger(const char* name, long lo, long hi, long fallback) {
  const char* text = std::getenv(name);
  if (text == nullptr || *text == '\0') return fallback;
  char* end = nullptr;
  errno = 0;
  const long value = std::strtol(text, &end, 10);
  if (errno != 0 || *end != '\0' || value < lo || value > hi)
    throw InputError(std::string(name) + ": expected an integer in [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "], got \"" + text + "\"");
  return value;
}

}  // namespace

int defaultSimThreads() {
  const unsigned hw = std::thread::hardware_concurrency();
  return static_cast<int>(std::clamp(hw, 1u, 2u));
}

int configureSimThreads(int flag) {
  const int threads =
      flag > 0 ? flag
               : static_cast<int>(envInteger("PARTSIM_THREADS", 1, 256, defaultSimThreads()));
  parallel::setThreads(threads);
  parallel::setGrainOverride(
      static_cast<std::size_t>(envInteger("PARTSIM_PARALLEL_GRAIN", 0, 1L << 30, 0)));
  return threads;
}

}  // namespace partsim
