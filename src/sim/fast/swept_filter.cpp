#include "sim/fast/swept_filter.h"

#include <atomic>
#include <cmath>
#include <limits>

namespace partsim::fast {

namespace {
std::atomic<bool> portableSweptOnly{false};
constexpr double kSlowRank = std::numeric_limits<double>::infinity();
}  // namespace

namespace detail {

// One candidate at a time, the pair test's expressions (ParticleContacts::pairContact's
// firstWithin), without a branch on the outcome.
std::size_t sweptCandidatesPortable(const SweptBodies& b, const SweptProbe& p, const Run* runs,
                                    std::size_t count, std::uint32_t* out) {
  std::size_t kept = 0;
  for (std::size_t r = 0; r < count; ++r)
    for (std::size_t q = runs[r].begin; q < runs[r].end; ++q) {
      const double *x = b.shape + 4 * q, *v = b.motion + 4 * q;
      const double d0[3] = {x[0] - p.x[0], x[1] - p.x[1], x[2] - p.x[2]};
      const double dv[3] = {p.h * (v[0] - p.v[0]), p.h * (v[1] - p.v[1]), p.h * (v[2] - p.v[2])};
      const double r2 = (d0[0] * d0[0] + d0[1] * d0[1]) + d0[2] * d0[2];
      const double distance = p.nearFactor * (p.radius + x[3]);
      const double c = r2 - distance * distance;
      const double a = (dv[0] * dv[0] + dv[1] * dv[1]) + dv[2] * dv[2];
      const double bb = (d0[0] * dv[0] + d0[1] * dv[1]) + d0[2] * dv[2];
      const double disc = bb * bb - a * c;
      // The root only where the pair test takes it (elsewhere a NaN, which no test keeps).
      const double root = disc >= 0.0 ? std::sqrt(disc) : std::numeric_limits<double>::quiet_NaN();
      const double s = (-bb - root) / a;
      const bool closing = a > 0.0 && !(bb >= 0.0) && !(disc < 0.0) && s <= 1.0;
      const double reach2 = b.rank[q] == kSlowRank ? p.reach2Slow : p.reach2;
      const bool keep = !(r2 > reach2) && b.rank[q] > p.rankLimit && (c <= 0.0 || closing);
      out[kept] = static_cast<std::uint32_t>(q);
      kept += keep;
    }
  return kept;
}

}  // namespace detail

void usePortableSweptFilter(bool on) { portableSweptOnly.store(on); }

std::size_t sweptCandidates(const SweptBodies& b, const SweptProbe& p, const Run* runs,
                            std::size_t count, std::uint32_t* out) {
#if defined(__x86_64__) && defined(__GNUC__)
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (avx2 && !portableSweptOnly.load(std::memory_order_relaxed))
    return detail::sweptCandidatesAvx2(b, p, runs, count, out);
#endif
  return detail::sweptCandidatesPortable(b, p, runs, count, out);
}

}  // namespace partsim::fast
