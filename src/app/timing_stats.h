// timing_stats.h — how `partsim study` turns repeated wall-time measurements into one point:
// the median of at least kMinTimedRuns runs, with the min and the max (the plots' bars).
// A median resists the occasional slow run on a shared machine; the min–max range shows how
// far one measurement can be trusted.
#pragma once

#include <functional>
#include <vector>

namespace partsim {

inline constexpr int kMinTimedRuns = 5;

struct TimingStats {
  double median = 0.0, min = 0.0, max = 0.0;
  int runs = 0;
};

// Median (the mean of the two middle values for an even count), min and max of `samples`;
// all 0 for none.
TimingStats timingStats(std::vector<double> samples);

// Calls `once` (one measurement, e.g. seconds per simulated second) `runs` times (at least
// 1) and summarises the results.
TimingStats timeRepeated(int runs, const std::function<double()>& once);

}  // namespace partsim
