#include "sim/forces/unary.h"

#include "sim/particle_system.h"

namespace partsim {

void Gravity::apply(ParticleSystem& ps) {
  const std::size_t n = ps.count();
  double* f = ps.f.data();
  const double* m = ps.mass.data();
  const double gx = g_[0], gy = g_[1], gz = g_[2];
  for (std::size_t i = 0; i < n; ++i) {
    f[3 * i + 0] += m[i] * gx;
    f[3 * i + 1] += m[i] * gy;
    f[3 * i + 2] += m[i] * gz;
  }
}

double Gravity::potentialEnergy(const ParticleSystem& ps) const {
  double e = 0.0;
  const std::size_t n = ps.count();
  for (std::size_t i = 0; i < n; ++i) {
    if (ps.invMass[i] == 0.0) continue;
    const double* x = &ps.x[3 * i];
    e -= ps.mass[i] * (g_[0] * x[0] + g_[1] * x[1] + g_[2] * x[2]);
  }
  return e;
}

void ViscousDrag::apply(ParticleSystem& ps) {
  const std::size_t n3 = ps.f.size();
  double* f = ps.f.data();
  const double* v = ps.v.data();
  for (std::size_t i = 0; i < n3; ++i) f[i] -= k_ * v[i];
}

void ViscousDrag::addJacobianProducts(const ParticleSystem& ps, const double*, const double* dv,
                                      double* out, JacobianForm) const {
  if (!dv) return;
  const std::size_t n3 = ps.v.size();
  for (std::size_t i = 0; i < n3; ++i) out[i] -= k_ * dv[i];
}

}  // namespace partsim
