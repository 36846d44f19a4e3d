// stopwatch.h — monotonic wall-clock timing for the run summary, and the calling thread's CPU
// time (not stretched by other load on the machine, for a stage's own cost).
#pragma once

#include <time.h>

#include <chrono>

namespace partsim {

class Stopwatch {
 public:
  Stopwatch() : start_(Clock::now()) {}
  void restart() { start_ = Clock::now(); }
  double seconds() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }
  // The clock in seconds (from an unspecified start), for timing only some calls.
  static double now() {
    return std::chrono::duration<double>(Clock::now().time_since_epoch()).count();
  }

 private:
  using Clock = std::chrono::steady_clock;
  Clock::time_point start_;
};

// CPU time the calling thread has used, in seconds (CLOCK_THREAD_CPUTIME_ID, POSIX): the
// difference of two readings on one thread is its own work only.
inline double threadCpuSeconds() {
  timespec ts{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

}  // namespace partsim
