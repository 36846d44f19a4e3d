// contact_kernels.h — the per-particle arithmetic of resting contact and of the collision
// response, one inline function each, which the reference (ParticleSystem::applyContactForces
// and applyFriction, respond() in sim/collider.cpp) and the fast layer's loops
// (sim/fast/resting_contact.h) both call: the same operations in the same order, so the same
// bits by construction.
// - coulombFriction: Coulomb friction against the normal force N a resting particle's contact
//   force cancelled (limit = mu N): static while |f_t| <= mu N and the particle is (nearly)
//   still, kinetic (mu N against the sliding) otherwise.
// - oneSurfaceContact: Witkin & Baraff's contact force on a particle resting on one surface
//   (cancel the inward normal force f_n), then coulombFriction against N = -f_n.
// - responseVelocity, stopIfStuck: respond()'s velocity update at a contact (the lecture's
//   v' = (1 - friction) v_T - k_r v_N, or rest) and the stop of a stuck particle's drift.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "sim/params.h"

namespace partsim::contact {

// What coulombFriction did: sticks (static friction held, f = 0), else slide = |v_t| where
// kinetic friction acted against the sliding (0: not moving, mu N against f_t instead).
struct Friction {
  bool sticks = false;
  double slide = 0.0;
};

// Coulomb friction on accumulator fi (its normal forces already cancelled), limit = mu N, vt
// the tangential velocity, stick2 the squared sticking speed.
[[gnu::always_inline]] inline Friction coulombFriction(double* fi, double limit, const double* vt,
                                                       double stick2) {
  double vtLen2 = 0.0, ftLen2 = 0.0;
  for (int k = 0; k < 3; ++k) {
    vtLen2 += vt[k] * vt[k];
    ftLen2 += fi[k] * fi[k];
  }
  if (vtLen2 < stick2 && ftLen2 <= limit * limit) {
    for (int k = 0; k < 3; ++k) fi[k] = 0.0;  // static friction holds
    return {true, 0.0};
  }
  if (vtLen2 > 0.0) {  // kinetic: mu N against the sliding
    const double len = std::sqrt(vtLen2);
    for (int k = 0; k < 3; ++k) fi[k] -= limit / len * vt[k];
    return {false, len};
  }
  // Not moving, tangential force above mu N: mu N against that force (less than it).
  const double len = std::sqrt(ftLen2);
  if (len > 0.0) {
    const double s = limit / len;
    for (int k = 0; k < 3; ++k) fi[k] -= s * fi[k];
  }
  return {};
}

// The contact force of a particle resting on one surface (unit normal nrm, friction
// coefficient mu), velocity vi, on its accumulator fi; pressed and sticking get the flags
// (sticking is left as it is where mu = 0). Returns whether friction acted, with mu N and
// what it did, for an implicit step's friction drag.
struct OneSurface {
  bool friction = false;
  double limit = 0.0;
  Friction result;
};
[[gnu::always_inline]] inline OneSurface oneSurfaceContact(const float* nrm, float mu,
                                                           const double* vi, double stick2,
                                                           double* fi, std::uint8_t& pressed,
                                                           std::uint8_t& sticking) {
  const double fn = fi[0] * nrm[0] + fi[1] * nrm[1] + fi[2] * nrm[2];
  pressed = fn < 0.0;
  if (fn >= 0.0) {  // pulled off the surface: no contact force
    sticking = 0;
    return {};
  }
  for (int k = 0; k < 3; ++k) fi[k] -= fn * nrm[k];  // the contact force cancels f_n
  if (!(mu > 0.0f)) return {};
  const double vn = vi[0] * nrm[0] + vi[1] * nrm[1] + vi[2] * nrm[2];
  double vt[3];
  for (int k = 0; k < 3; ++k) vt[k] = vi[k] - vn * nrm[k];
  const double limit = mu * -fn;  // mu N, N = -f_n
  const Friction f = coulombFriction(fi, limit, vt, stick2);
  sticking = f.sticks;
  return {true, limit, f};
}

// respond()'s velocity update of v at a contact with unit normal n (pointing to the legal
// side). Not an impact (v_N > -restSpeed): the normal velocity is zeroed if inward and the
// contact rests if v_N < restSpeed. An impact: v' = (1 - friction) v_T + k_r |v_N| n, or
// (1 - friction) v_T at rest when k_r |v_N| < restSpeed. Returns whether it rests; vn gets
// v_N before, vt the tangential velocity after.
[[gnu::always_inline]] inline bool responseVelocity(double* v, const double* n,
                                                    const ContactParams& c, double restSpeed,
                                                    double& vn, double* vt) {
  vn = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
  for (int k = 0; k < 3; ++k) vt[k] = v[k] - vn * n[k];
  bool rest;
  if (vn > -restSpeed) {
    rest = vn < restSpeed;
    if (vn < 0.0)
      for (int k = 0; k < 3; ++k) v[k] = vt[k];
  } else {
    const double outgoing = -c.restitution * vn;  // k_r |v_N|
    rest = outgoing < restSpeed;
    const double keep = 1.0 - c.friction;
    for (int k = 0; k < 3; ++k) v[k] = keep * vt[k] + (rest ? 0.0 : outgoing) * n[k];
    for (int k = 0; k < 3; ++k) vt[k] *= keep;
  }
  return rest;
}

// A resting particle that stuck at the last force evaluation (sticking) and drifts slower
// than the sticking speed (|vt|² < stick2) stops: v = max(0, v_N) n.
[[gnu::always_inline]] inline void stopIfStuck(double* v, const double* n, double vn,
                                               const double* vt, bool sticking, double stick2) {
  const double vt2 = vt[0] * vt[0] + vt[1] * vt[1] + vt[2] * vt[2];
  if (sticking && vt2 < stick2)
    for (int k = 0; k < 3; ++k) v[k] = std::max(0.0, vn) * n[k];
}

}  // namespace partsim::contact
