#include "sim/forces/attraction.h"

#include <cmath>

#include "sim/particle_system.h"

namespace partsim {

void Attraction::apply(ParticleSystem& ps) {
  const std::size_t n = ps.count();
  const double* x = ps.x.data();
  double* f = ps.f.data();
  for (std::size_t p = 0; p < n; ++p) {
    for (std::size_t q = p + 1; q < n; ++q) {
      const double l[3] = {x[3 * p] - x[3 * q], x[3 * p + 1] - x[3 * q + 1],
                           x[3 * p + 2] - x[3 * q + 2]};
      const double r2 = l[0] * l[0] + l[1] * l[1] + l[2] * l[2] + soft2_;
      if (r2 == 0.0) continue;  // coincident and unsoftened: no direction, no force
      const double s = k_ * ps.mass[p] * ps.mass[q] / (r2 * std::sqrt(r2));
      for (int k = 0; k < 3; ++k) {
        f[3 * p + k] -= s * l[k];
        f[3 * q + k] += s * l[k];
      }
    }
  }
}

double Attraction::potentialEnergy(const ParticleSystem& ps) const {
  const std::size_t n = ps.count();
  double e = 0.0;
  for (std::size_t p = 0; p < n; ++p)
    for (std::size_t q = p + 1; q < n; ++q) {
      double r2 = soft2_;
      for (int k = 0; k < 3; ++k) {
        const double d = ps.x[3 * p + k] - ps.x[3 * q + k];
        r2 += d * d;
      }
      if (r2 > 0.0) e -= k_ * ps.mass[p] * ps.mass[q] / std::sqrt(r2);
    }
  return e;
}

}  // namespace partsim
