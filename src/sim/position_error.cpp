#include "sim/position_error.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

namespace partsim {

namespace {

// (id, index) of every particle, in ascending id. Particles are kept in ascending id
// already (ids are handed out in order, removal is a stable compaction), so this is one
// pass; the sort is a safety net that costs nothing on sorted input.
std::vector<std::pair<std::uint64_t, std::size_t>> byId(const ParticleSystem& ps) {
  std::vector<std::pair<std::uint64_t, std::size_t>> out(ps.count());
  for (std::size_t i = 0; i < ps.count(); ++i) out[i] = {ps.id[i], i};
  if (!std::is_sorted(out.begin(), out.end())) std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

PositionError positionError(const ParticleSystem& run, const ParticleSystem& reference) {
  const auto a = byId(run), b = byId(reference);
  PositionError e;
  double sum2 = 0.0;
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (a[i].first < b[j].first) {
      ++i;
    } else if (b[j].first < a[i].first) {
      ++j;
    } else {
      const std::size_t p = a[i].second, q = b[j].second;
      if (run.invMass[p] > 0.0) {
        double d2 = 0.0;
        for (int k = 0; k < 3; ++k) {
          const double d = run.x[3 * p + k] - reference.x[3 * q + k];
          d2 += d * d;
        }
        sum2 += d2;
        e.max = std::max(e.max, std::sqrt(d2));
        ++e.matched;
      }
      ++i, ++j;
    }
  }
  if (e.matched > 0) e.rms = std::sqrt(sum2 / static_cast<double>(e.matched));
  return e;
}

}  // namespace partsim
