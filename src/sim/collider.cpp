#include "sim/collider.h"

#include <cmath>

#include "sim/particle_system.h"

namespace partsim {
namespace {

constexpr double kEpsilon = 1e-9;  // "on the surface" tolerance, metres

// Response at a contact with unit normal n (pointing to the legal side).
// Returns true when the particle ends in resting contact.
bool respond(double* v, const double* n, const ContactParams& c, double restSpeed) {
  const double vn = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
  if (vn >= 0.0) return vn < restSpeed;  // leaving (or resting if it barely moves)
  double vt[3];
  for (int k = 0; k < 3; ++k) vt[k] = v[k] - vn * n[k];
  const double outgoing = -c.restitution * vn;  // k_r |v_N|
  const double keep = 1.0 - c.friction;
  const bool rest = outgoing < restSpeed;
  for (int k = 0; k < 3; ++k) v[k] = keep * vt[k] + (rest ? 0.0 : outgoing) * n[k];
  return rest;
}

void markResting(ParticleSystem& ps, std::size_t i, const double* n) {
  ps.resting[i] = 1;
  for (int k = 0; k < 3; ++k) ps.restingNormal[3 * i + k] = static_cast<float>(n[k]);
}

}  // namespace

PlaneCollider::PlaneCollider(std::array<double, 3> point, std::array<double, 3> normal,
                             ContactParams c)
    : p_(point), c_(c) {
  const double len =
      std::sqrt(normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2]);
  for (int k = 0; k < 3; ++k) n_[k] = normal[k] / len;
}

double PlaneCollider::distance(const double* q) const {
  return (q[0] - p_[0]) * n_[0] + (q[1] - p_[1]) * n_[1] + (q[2] - p_[2]) * n_[2];
}

void PlaneCollider::collide(ParticleSystem& ps, const double*, double restSpeed) {
  const std::size_t n = ps.count();
  for (std::size_t i = 0; i < n; ++i) {
    double* x = &ps.x[3 * i];
    const double d = distance(x);
    if (d >= kEpsilon) continue;         // clearly on the legal side
    if (ps.invMass[i] == 0.0) continue;  // pinned particles are never moved
    if (d < 0.0)
      for (int k = 0; k < 3; ++k) x[k] -= d * n_[k];  // crossed: back onto the surface
    double* v = &ps.v[3 * i];
    if (respond(v, n_.data(), c_, restSpeed)) markResting(ps, i, n_.data());
    ++contacts;
  }
}

SphereCollider::SphereCollider(std::array<double, 3> center, double radius, ContactParams c)
    : c_(center), r_(radius), cp_(c) {}

double SphereCollider::distance(const double* q) const {
  const double d[3] = {q[0] - c_[0], q[1] - c_[1], q[2] - c_[2]};
  return std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) - r_;
}

void SphereCollider::collide(ParticleSystem& ps, const double* xPrev, double restSpeed) {
  const std::size_t n = ps.count();
  for (std::size_t i = 0; i < n; ++i) {
    if (ps.invMass[i] == 0.0) continue;
    double* x = &ps.x[3 * i];
    double d = distance(x);
    if (d >= kEpsilon && xPrev != nullptr) {
      // Swept test: did the segment xPrev -> x pass through the sphere during the step?
      const double* x0 = &xPrev[3 * i];
      const double s[3] = {x[0] - x0[0], x[1] - x0[1], x[2] - x0[2]};
      const double m[3] = {x0[0] - c_[0], x0[1] - c_[1], x0[2] - c_[2]};
      const double a = s[0] * s[0] + s[1] * s[1] + s[2] * s[2];
      const double b = m[0] * s[0] + m[1] * s[1] + m[2] * s[2];
      const double cc = m[0] * m[0] + m[1] * m[1] + m[2] * m[2] - r_ * r_;
      const double disc = b * b - a * cc;
      if (a > 0.0 && cc > 0.0 && b < 0.0 && disc > 0.0) {
        const double u = (-b - std::sqrt(disc)) / a;  // first entry, in [0, 1] if it hit
        if (u <= 1.0)
          for (int k = 0; k < 3; ++k) x[k] = x0[k] + u * s[k];
        d = distance(x);
        if (u > 1.0) continue;
      } else {
        continue;
      }
    } else if (d >= kEpsilon) {
      continue;
    }
    const double r[3] = {x[0] - c_[0], x[1] - c_[1], x[2] - c_[2]};
    const double len = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
    const double nrm[3] = {len > 0 ? r[0] / len : 0.0, len > 0 ? r[1] / len : 1.0,
                           len > 0 ? r[2] / len : 0.0};
    if (d < 0.0)
      for (int k = 0; k < 3; ++k) x[k] = c_[k] + r_ * nrm[k];  // back onto the surface
    if (respond(&ps.v[3 * i], nrm, cp_, restSpeed)) markResting(ps, i, nrm);
    ++contacts;
  }
}

}  // namespace partsim
