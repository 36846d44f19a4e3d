#include "sim/fast/spring_step_terms.h"

#include <algorithm>
#include <atomic>
#include <cmath>

#include "sim/forces/spring.h"

namespace partsim::fast {

namespace {
std::atomic<bool> portableStepTermsOnly{false};  // usePortableSpringStepTerms (tests)
}

void detail::springStepTermsPortable(const SpringDef* springs, std::size_t begin, std::size_t end,
                                     const double* x, const double* v, double h,
                                     const SpringStepTerms& out) {
  for (std::size_t k = begin; k < end; ++k) {
    const SpringDef& s = springs[k];
    SpringLinearisation& L = out.lin[out.slot[k]];
    L.a = static_cast<std::uint32_t>(s.a), L.b = static_cast<std::uint32_t>(s.b);
    double l[3], d[3];
    for (int c = 0; c < 3; ++c) {
      l[c] = x[3 * s.a + c] - x[3 * s.b + c];
      d[c] = v[3 * s.a + c] - v[3 * s.b + c];
    }
    const double len = std::sqrt((l[0] * l[0] + l[1] * l[1]) + l[2] * l[2]);
    if (len < 1e-12) {  // no force, no Jacobian (spring.cpp)
      L.u[0] = L.u[1] = L.u[2] = L.alpha = L.beta = 0.0;
      out.acts[k] = 0;
      continue;
    }
    out.acts[k] = 1;
    const double ldotl = (d[0] * l[0] + d[1] * l[1]) + d[2] * l[2];
    const double mag = s.ks * (len - s.rest) + s.kd * ldotl / len;
    double* fa = &out.fa4[4 * k];
    for (int c = 0; c < 3; ++c) fa[c] = -mag * l[c] / len;
    for (int c = 0; c < 3; ++c) L.u[c] = l[c] / len;
    const double t = std::max(0.0, 1.0 - s.rest / len);
    L.alpha = h * h * s.ks * (1.0 - t) + h * s.kd;
    L.beta = h * h * s.ks * t;
    if (!out.df4) continue;
    const double* u = L.u;
    const double udldot = (u[0] * 0.0 + u[1] * 0.0) + u[2] * 0.0;  // u·0, its signed zero
    const double udl = (u[0] * d[0] + u[1] * d[1]) + u[2] * d[2];
    double* df = &out.df4[4 * k];
    for (int c = 0; c < 3; ++c) {
      const double pdl = d[c] - udl * u[c];
      df[c] = -s.ks * (udl * u[c] + t * pdl) - s.kd * udldot * u[c];
    }
  }
}

void usePortableSpringStepTerms(bool on) { portableStepTermsOnly.store(on); }

void springStepTerms(const SpringDef* springs, std::size_t begin, std::size_t end, const double* x,
                     const double* v, double h, const SpringStepTerms& out) {
#if defined(__x86_64__) && defined(__GNUC__)
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (avx2 && !portableStepTermsOnly.load(std::memory_order_relaxed)) {
    detail::springStepTermsAvx2(springs, begin, end, x, v, h, out);
    return;
  }
#endif
  detail::springStepTermsPortable(springs, begin, end, x, v, h, out);
}

}  // namespace partsim::fast
