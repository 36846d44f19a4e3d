// unit_normal.h — a contact's normal (stored as float) in double precision, rescaled to unit
// length there (and, for a particle resting on several surfaces, an orthonormal basis of
// their normals), so that I - n nᵀ is a projector to rounding: the implicit solve's filter
// S A S and the friction drag's c (I - n nᵀ) then stay symmetric, which conjugate gradients
// needs. Used by every product and block of the implicit solve; the explicit contact force
// keeps the float normal. (Why: docs/notes-sim.md#unit-normals.)
#pragma once

#include <cmath>

#include "sim/particle_state.h"

namespace partsim {

inline void unitNormal(const float* f, double* n) {
  const double x = f[0], y = f[1], z = f[2];
  const double len = std::sqrt(x * x + y * y + z * z);
  const double inv = len > 0.0 ? 1.0 / len : 0.0;
  n[0] = x * inv, n[1] = y * inv, n[2] = z * inv;
}

// An orthonormal basis q[0 .. m) of the span of the contact normals whose bit is set in
// `mask` (bit 0: the first surface, `first`; bit k: more->normal[k - 1]; more may be null),
// by Gram-Schmidt in double precision: the first is unitNormal() of its normal, a later one
// within about 0.06° of the span already found adds nothing; returns m. I - sum q qᵀ is then
// the projector onto the directions all those surfaces leave free.
inline int contactBasis(const ParticleState::Contact& first,
                        const ParticleState::MoreContacts* more, unsigned mask, double q[][3]) {
  int m = 0;
  const int surfaces = 1 + (more ? more->count : 0);
  for (int s = 0; s < surfaces; ++s) {
    if (!(mask & (1u << s))) continue;
    double n[3];
    unitNormal(s == 0 ? first.normal : more->normal[s - 1], n);
    for (int j = 0; j < m; ++j) {
      const double d = n[0] * q[j][0] + n[1] * q[j][1] + n[2] * q[j][2];
      for (int k = 0; k < 3; ++k) n[k] -= d * q[j][k];
    }
    if (m > 0) {
      const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      if (!(len > 1e-3)) continue;
      for (double& x : n) x /= len;
    }
    for (int k = 0; k < 3; ++k) q[m][k] = n[k];
    ++m;
  }
  return m;
}

// a -= sum over j < m of (a·q_j) q_j (q orthonormal: a's part in the directions q leave free).
inline void projectOut(const double q[][3], int m, double* a) {
  for (int j = 0; j < m; ++j) {
    const double an = a[0] * q[j][0] + a[1] * q[j][1] + a[2] * q[j][2];
    for (int k = 0; k < 3; ++k) a[k] -= an * q[j][k];
  }
}

}  // namespace partsim
