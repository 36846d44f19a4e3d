#include "sim/forces/unary.h"

#include "sim/particle_system.h"

namespace partsim {

void PerParticleForce::apply(ParticleSystem& ps) { applyRange(ps, 0, ps.count(), ps.f.data()); }

void Gravity::applyRange(const ParticleSystem& ps, std::size_t begin, std::size_t end, double* f) {
  const double* m = ps.mass.data() + begin;
  const double gx = g_[0], gy = g_[1], gz = g_[2];
  for (std::size_t i = 0; i < end - begin; ++i) {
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

void ViscousDrag::applyRange(const ParticleSystem& ps, std::size_t begin, std::size_t end,
                             double* f) {
  const double* v = ps.v.data() + 3 * begin;
  for (std::size_t i = 0; i < 3 * (end - begin); ++i) f[i] -= k_ * v[i];
}

void ViscousDrag::addJacobianProducts(const ParticleSystem& ps, const double*, const double* dv,
                                      double* out, JacobianForm) const {
  if (!dv) return;
  const std::size_t n3 = ps.v.size();
  for (std::size_t i = 0; i < n3; ++i) out[i] -= k_ * dv[i];
}

void ViscousDrag::prepareImplicit(const ParticleSystem& ps, double h) {
  hk_ = h * k_;
  n_ = ps.count();
}

void ViscousDrag::addSystemProduct(const double* p, double* out) const {
  for (std::size_t i = 0; i < 3 * n_; ++i) out[i] += hk_ * p[i];
}

void ViscousDrag::addDiagonalBlocks(double* blocks) const {
  for (std::size_t i = 0; i < n_; ++i)
    for (int c = 0; c < 3; ++c) blocks[6 * i + c] += hk_;
}

}  // namespace partsim
