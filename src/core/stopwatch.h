// stopwatch.h — monotonic wall-clock timing for the run summary.
#pragma once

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

}  // namespace partsim
