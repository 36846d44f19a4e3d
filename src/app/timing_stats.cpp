#include "app/timing_stats.h"

#include <algorithm>

namespace partsim {

TimingStats timingStats(std::vector<double> samples) {
  TimingStats t;
  if (samples.empty()) return t;
  std::sort(samples.begin(), samples.end());
  const std::size_t n = samples.size();
  t.median = n % 2 ? samples[n / 2] : 0.5 * (samples[n / 2 - 1] + samples[n / 2]);
  t.min = samples.front();
  t.max = samples.back();
  t.runs = static_cast<int>(n);
  return t;
}

TimingStats timeRepeated(int runs, const std::function<double()>& once) {
  std::vector<double> samples;
  for (int i = 0; i < std::max(runs, 1); ++i) samples.push_back(once());
  return timingStats(std::move(samples));
}

}  // namespace partsim
