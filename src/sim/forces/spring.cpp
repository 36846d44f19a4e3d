#include "sim/forces/spring.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "sim/particle_system.h"

namespace partsim {

std::string DampedSprings::name() const { return label_ + " x" + std::to_string(springs_.size()); }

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

std::string DampedSprings::involvement(const ParticleSystem& ps, std::size_t i, double h) const {
  double ks = -1.0;
  std::size_t n = 0;
  for (const SpringDef& s : springs_)
    if (s.a == i || s.b == i) ks = std::max(ks, s.ks), ++n;
  if (n == 0) return {};
  const double ratio = ps.invMass[i] * ks * h * h;
  char buf[160];
  std::snprintf(buf, sizeof buf,
                "%s (%zu on it, stiffest ks = %g N/m: ks·h²/m = %.3g, explicit methods need ≪ 1)",
                name().c_str(), n, ks, ratio);
  return buf;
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

void DampedSprings::addJacobianProducts(const ParticleSystem& ps, const double* dx,
                                        const double* dv, double* out, JacobianForm form) const {
  const double* x = ps.x.data();
  const double* v = ps.v.data();
  const bool exact = form == JacobianForm::Exact;
  for (const SpringDef& s : springs_) {
    double l[3], ldot[3], dl[3] = {0, 0, 0}, dldot[3] = {0, 0, 0};
    for (int k = 0; k < 3; ++k) {
      l[k] = x[3 * s.a + k] - x[3 * s.b + k];
      ldot[k] = v[3 * s.a + k] - v[3 * s.b + k];
      if (dx) dl[k] = dx[3 * s.a + k] - dx[3 * s.b + k];
      if (dv) dldot[k] = dv[3 * s.a + k] - dv[3 * s.b + k];
    }
    const double len = std::sqrt(l[0] * l[0] + l[1] * l[1] + l[2] * l[2]);
    if (len < 1e-12) continue;  // no force there (apply), so no Jacobian
    double u[3];
    for (int k = 0; k < 3; ++k) u[k] = l[k] / len;
    const double udl = u[0] * dl[0] + u[1] * dl[1] + u[2] * dl[2];
    const double udldot = u[0] * dldot[0] + u[1] * dldot[1] + u[2] * dldot[2];
    const double stretch = 1.0 - s.rest / len;  // transverse stiffness factor
    const double transverse = exact ? stretch : std::max(0.0, stretch);
    double df[3];  // K dl + D dl̇, the change of f_a (f_b changes by -df)
    for (int k = 0; k < 3; ++k) {
      const double pdl = dl[k] - udl * u[k];  // P dl
      df[k] = -s.ks * (udl * u[k] + transverse * pdl) - s.kd * udldot * u[k];
    }
    if (exact && s.kd != 0.0) {
      // Position derivative of the damping force: -kd [u (P l̇)·dl + (l̇·u) P dl] / |l|.
      const double uldot = u[0] * ldot[0] + u[1] * ldot[1] + u[2] * ldot[2];
      double pldotDl = 0.0;
      for (int k = 0; k < 3; ++k) pldotDl += (ldot[k] - uldot * u[k]) * dl[k];
      for (int k = 0; k < 3; ++k) {
        const double pdl = dl[k] - udl * u[k];
        df[k] -= s.kd * (u[k] * pldotDl + uldot * pdl) / len;
      }
    }
    for (int k = 0; k < 3; ++k) {
      out[3 * s.a + k] += df[k];
      out[3 * s.b + k] -= df[k];
    }
  }
}

void DampedSprings::prepareImplicit(const ParticleSystem& ps, double h) {
  // The symmetric form of addJacobianProducts, once per step: -(h² K + h D) = α u uᵀ + β I.
  const double* x = ps.x.data();
  lin_.resize(springs_.size());
  for (std::size_t k = 0; k < springs_.size(); ++k) {
    const SpringDef& s = springs_[k];
    Linearised& L = lin_[k];
    double l[3];
    for (int c = 0; c < 3; ++c) l[c] = x[3 * s.a + c] - x[3 * s.b + c];
    const double len = std::sqrt(l[0] * l[0] + l[1] * l[1] + l[2] * l[2]);
    if (len < 1e-12) {  // no force there (apply), so no Jacobian
      L = Linearised{{0, 0, 0}, 0.0, 0.0};
      continue;
    }
    for (int c = 0; c < 3; ++c) L.u[c] = l[c] / len;
    const double transverse = std::max(0.0, 1.0 - s.rest / len);
    L.alpha = h * h * s.ks * (1.0 - transverse) + h * s.kd;
    L.beta = h * h * s.ks * transverse;
  }
}

void DampedSprings::addSystemProduct(const double* p, double* out) const {
  for (std::size_t k = 0; k < springs_.size(); ++k) {
    const std::size_t a = springs_[k].a, b = springs_[k].b;
    const Linearised& L = lin_[k];
    const double d[3] = {p[3 * a] - p[3 * b], p[3 * a + 1] - p[3 * b + 1],
                         p[3 * a + 2] - p[3 * b + 2]};
    const double s = L.alpha * (L.u[0] * d[0] + L.u[1] * d[1] + L.u[2] * d[2]);
    for (int c = 0; c < 3; ++c) {
      const double q = s * L.u[c] + L.beta * d[c];  // C (p_a - p_b)
      out[3 * a + c] += q;
      out[3 * b + c] -= q;
    }
  }
}

void DampedSprings::addDiagonalBlocks(double* blocks) const {
  for (std::size_t k = 0; k < springs_.size(); ++k) {
    const Linearised& L = lin_[k];
    const double c[6] = {L.alpha * L.u[0] * L.u[0] + L.beta, L.alpha * L.u[1] * L.u[1] + L.beta,
                         L.alpha * L.u[2] * L.u[2] + L.beta, L.alpha * L.u[0] * L.u[1],
                         L.alpha * L.u[0] * L.u[2],          L.alpha * L.u[1] * L.u[2]};
    for (const std::size_t i : {springs_[k].a, springs_[k].b})
      for (int e = 0; e < 6; ++e) blocks[6 * i + e] += c[e];
  }
}

}  // namespace partsim
