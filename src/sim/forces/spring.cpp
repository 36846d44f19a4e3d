#include "sim/forces/spring.h"

#include <cmath>

#include "sim/particle_system.h"

namespace partsim {

std::string DampedSprings::name() const { return "springs x" + std::to_string(springs_.size()); }

void DampedSprings::apply(ParticleSystem& ps) {
  double* f = ps.f.data();
  const double* x = ps.x.data();
  const double* v = ps.v.data();
  for (const SpringDef& s : springs_) {
    double l[3], ldot[3];
    for (int k = 0; k < 3; ++k) {
      l[k] = x[3 * s.a + k] - x[3 * s.b + k];
      ldot[k] = v[3 * s.a + k] - v[3 * s.b + k];
    }
    const double len = std::sqrt(l[0] * l[0] + l[1] * l[1] + l[2] * l[2]);
    // As |l| -> 0 the direction l/|l| is undefined; the spring then exerts no force
    // (by symmetry there is no preferred direction), instead of dividing by zero.
    if (len < 1e-12) continue;
    const double ldotl = ldot[0] * l[0] + ldot[1] * l[1] + ldot[2] * l[2];
    const double mag = s.ks * (len - s.rest) + s.kd * ldotl / len;
    for (int k = 0; k < 3; ++k) {
      const double fa = -mag * l[k] / len;
      f[3 * s.a + k] += fa;
      f[3 * s.b + k] -= fa;
    }
  }
}

double DampedSprings::potentialEnergy(const ParticleSystem& ps) const {
  double e = 0.0;
  for (const SpringDef& s : springs_) {
    double l2 = 0.0;
    for (int k = 0; k < 3; ++k) {
      const double d = ps.x[3 * s.a + k] - ps.x[3 * s.b + k];
      l2 += d * d;
    }
    const double stretch = std::sqrt(l2) - s.rest;
    e += 0.5 * s.ks * stretch * stretch;
  }
  return e;
}

}  // namespace partsim
