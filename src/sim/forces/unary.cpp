#include "sim/forces/unary.h"

#include "core/parallel.h"
#include "sim/particle_system.h"

namespace partsim {

void Gravity::apply(ParticleSystem& ps) {
  double* f = ps.f.data();
  const double* m = ps.mass.data();
  const double gx = g_[0], gy = g_[1], gz = g_[2];
  parallel::forRange(ps.count(), parallel::kGrainParticles, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      f[3 * i + 0] += m[i] * gx;
      f[3 * i + 1] += m[i] * gy;
      f[3 * i + 2] += m[i] * gz;
    }
  });
}

double Gravity::potentialEnergy(const ParticleSystem& ps) const {
  return parallel::sum(ps.count(), parallel::kChunk, [&](std::size_t b, std::size_t end) {
    double e = 0.0;
    for (std::size_t i = b; i < end; ++i) {
      if (ps.invMass[i] == 0.0) continue;
      const double* x = &ps.x[3 * i];
      e -= ps.mass[i] * (g_[0] * x[0] + g_[1] * x[1] + g_[2] * x[2]);
    }
    return e;
  });
}

void ViscousDrag::apply(ParticleSystem& ps) {
  double* f = ps.f.data();
  const double* v = ps.v.data();
  parallel::forRange(ps.f.size(), parallel::kGrainDoubles, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) f[i] -= k_ * v[i];
  });
}

void ViscousDrag::addJacobianProducts(const ParticleSystem& ps, const double*, const double* dv,
                                      double* out, JacobianForm) const {
  if (!dv) return;
  parallel::forRange(ps.v.size(), parallel::kGrainDoubles, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) out[i] -= k_ * dv[i];
  });
}

}  // namespace partsim
