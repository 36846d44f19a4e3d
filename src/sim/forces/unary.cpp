#include "sim/forces/unary.h"

#include <algorithm>

#include "core/parallel.h"
#include "sim/particle_system.h"

namespace partsim {

void PerParticleForce::apply(ParticleSystem& ps) {
  // Each particle independently (parallel.h): any split gives the same values.
  double* f = ps.f.data();
  const double t = ps.t;
  parallel::forRange(ps.count(), grain(),
                     [&](std::size_t b, std::size_t e) { applyRange(ps, b, e, t, f + 3 * b); });
}

std::size_t PerParticleForce::grain() const { return parallel::kGrainParticles; }

double PerParticleForce::nonConservativePower(const ParticleSystem& ps) const {
  if (conservative()) return 0.0;
  // One block of particles at a time into a small buffer: no allocation of 3n doubles.
  constexpr std::size_t kChunk = 256;
  double f[3 * kChunk];
  double power = 0.0;
  for (std::size_t b = 0; b < ps.count(); b += kChunk) {
    const std::size_t e = std::min(ps.count(), b + kChunk);
    std::fill(f, f + 3 * (e - b), 0.0);
    applyRange(ps, b, e, ps.t, f);
    for (std::size_t i = b; i < e; ++i) {
      if (ps.invMass[i] == 0.0) continue;  // pinned: no work, as no kinetic energy
      for (std::size_t k = 3 * i; k < 3 * i + 3; ++k) power += f[k - 3 * b] * ps.v[k];
    }
  }
  return power;
}

void Gravity::applyRange(const ParticleSystem& ps, std::size_t begin, std::size_t end, double,
                         double* f) const {
  const double* m = ps.mass.data() + begin;
  const double gx = g_[0], gy = g_[1], gz = g_[2];
  for (std::size_t i = 0; i < end - begin; ++i) {
    f[3 * i + 0] += m[i] * gx;
    f[3 * i + 1] += m[i] * gy;
    f[3 * i + 2] += m[i] * gz;
  }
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

void ViscousDrag::applyRange(const ParticleSystem& ps, std::size_t begin, std::size_t end, double,
                             double* f) const {
  const double* v = ps.v.data() + 3 * begin;
  for (std::size_t i = 0; i < 3 * (end - begin); ++i) f[i] -= k_ * v[i];
}

void ViscousDrag::addJacobianProducts(const ParticleSystem& ps, const double*, const double* dv,
                                      double* out, JacobianForm) const {
  if (!dv) return;
  parallel::forRange(ps.v.size(), parallel::kGrainDoubles, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) out[i] -= k_ * dv[i];
  });
}

void ViscousDrag::prepareImplicit(const ParticleSystem& ps, double h, double*) {
  hk_ = h * k_;  // no ∂f/∂x: nothing to add to kv (as addJacobianProducts with dv null)
  n_ = ps.count();
}

void ViscousDrag::addSystemProduct(const double* p, double* out) const {
  parallel::forRange(3 * n_, parallel::kGrainDoubles, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) out[i] += hk_ * p[i];
  });
}

void ViscousDrag::addDiagonalBlocks(double* blocks) const {
  for (std::size_t i = 0; i < n_; ++i)
    for (int c = 0; c < 3; ++c) blocks[6 * i + c] += hk_;
}

}  // namespace partsim
