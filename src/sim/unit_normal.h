// unit_normal.h — a contact's normal (stored as float) in double precision, rescaled to unit
// length there, so that I - n nᵀ is a projector to rounding: the implicit solve's filter
// S A S and the friction drag's c (I - n nᵀ) then stay symmetric, which conjugate gradients
// needs. Used by every product and block of the implicit solve; the explicit contact force
// keeps the float normal. (Why: docs/notes-sim.md#unit-normals.)
#pragma once

#include <cmath>

namespace partsim {

inline void unitNormal(const float* f, double* n) {
  const double x = f[0], y = f[1], z = f[2];
  const double len = std::sqrt(x * x + y * y + z * z);
  const double inv = len > 0.0 ? 1.0 / len : 0.0;
  n[0] = x * inv, n[1] = y * inv, n[2] = z * inv;
}

}  // namespace partsim
