#include "sim/fast/spring_padded_product.h"

#include <algorithm>
#include <atomic>
#include <cstddef>

#include "core/fast_paths.h"

namespace partsim::fast {

static_assert(offsetof(SpringLinearisation, alpha) == 3 * sizeof(double),
              "u then alpha: one 4-wide load");

namespace {
std::atomic<bool> portableOnly{false};  // usePortableSpringProduct (tests)
}

void detail::scatterSpringsPaddedPortable(const SpringLinearisation* lin, std::size_t count,
                                          const double* __restrict p, double* __restrict out) {
  for (std::size_t k = 0; k < count; ++k) {
    const SpringLinearisation& L = lin[k];
    const double* pa = &p[4 * std::size_t{L.a}];
    const double* pb = &p[4 * std::size_t{L.b}];
    const double w[4] = {L.u[0], L.u[1], L.u[2], L.alpha};
    double d[4], v[4], q[4];
    for (int c = 0; c < 4; ++c) d[c] = pa[c] - pb[c];
    for (int c = 0; c < 4; ++c) v[c] = w[c] * d[c];
    const double sv = L.alpha * ((v[0] + v[2]) + (v[1] + v[3]));
    for (int c = 0; c < 4; ++c) q[c] = sv * w[c] + L.beta * d[c];
    for (int c = 0; c < 4; ++c) out[4 * std::size_t{L.a} + c] += q[c];
    for (int c = 0; c < 4; ++c) out[4 * std::size_t{L.b} + c] -= q[c];
  }
}

std::vector<std::uint32_t> levelOrder(const std::vector<std::uint32_t>& a,
                                      const std::vector<std::uint32_t>& b, std::size_t particles) {
  const std::size_t count = a.size();
  std::vector<std::uint32_t> last(particles, 0), level(count), rank(count);
  std::uint32_t levels = 0;
  for (std::size_t k = 0; k < count; ++k) {
    level[k] = std::max(last[a[k]], last[b[k]]) + 1;
    last[a[k]] = last[b[k]] = level[k];
    levels = std::max(levels, level[k]);
  }
  std::vector<std::size_t> start(std::size_t{levels} + 2, 0);  // counting sort by level
  for (const std::uint32_t l : level) ++start[l + 1];
  for (std::size_t l = 1; l < start.size(); ++l) start[l] += start[l - 1];
  for (std::size_t k = 0; k < count; ++k) rank[k] = static_cast<std::uint32_t>(start[level[k]]++);
  return rank;
}

void usePortableSpringProduct(bool on) { portableOnly.store(on); }

void scatterSpringsPadded(const SpringLinearisation* lin, std::size_t count, const double* p4,
                          double* out4) {
#if defined(__x86_64__) && defined(__GNUC__)
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (avx2 && fast::enabled() && !portableOnly.load(std::memory_order_relaxed)) {
    detail::scatterSpringsPaddedAvx2(lin, count, p4, out4);
    return;
  }
#endif
  detail::scatterSpringsPaddedPortable(lin, count, p4, out4);
}

}  // namespace partsim::fast
