// resting_contact.h — fast layer: the resting-contact work of a block of particles that rest
// on one surface each (ParticleState::moreContacts empty: one collider, touched at one point),
// for the blocks of sim/fast/world_blocks.cpp, so that a block whose particles all rest (a
// heap settled on the floor) costs about what one in flight does.
// - contactForces: ParticleSystem::applyContactForces for explicit evaluations (no friction
//   drag): Witkin & Baraff's contact force cancels the inward normal force of a resting
//   particle, then Coulomb friction against it (static below the sticking speed, kinetic
//   otherwise). One inlined loop over the block (the reference finds each resting particle
//   with a memchr call and handles corners too); its branches follow the reference's, which
//   a settled heap takes the same way every time.
// - collidePlane: PlaneCollider::collideRange and respond (sim/collider.cpp): a particle at or
//   below the plane is put back on it, bounces (v' = (1 - friction) v_T - k_r v_N) or comes
//   to rest, and a resting particle that stuck stops. The groups of 32 near the plane go
//   through one inlined loop (the reference calls respond() per particle).
// The same operations in the same order per particle as the reference: the same bits
// (tests/test_fast_paths_resting.cpp runs both on a heap at rest with friction and sticking).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "sim/collider.h"
#include "sim/particle_system.h"

namespace partsim::fast {

// The contact forces of the resting particles of [begin, end) into their accumulators f
// (f[3 (i - begin) + k] for particle i), as ps.applyContactForces(begin, end, f): pressed and
// sticking (indexed from begin; ps.pressed.data() + begin, or scratch) get the flags it sets.
// Needs ps.moreContacts empty.
void contactForces(const ParticleSystem& ps, std::size_t begin, std::size_t end, double* f,
                   std::uint8_t* pressed, std::uint8_t* sticking);

// The power Σ f_contact · v of the contact forces the resting particles of [begin, end) would
// get on accumulators f (indexed as above), which are left as they are, as are the flags
// (ParticleSystem::contactPower on the range; a pinned particle never rests). Needs
// ps.moreContacts empty.
double contactPower(const ParticleSystem& ps, std::size_t begin, std::size_t end, const double* f);

// contactPower with the accumulator of particle i computed by forceOf(i, fi) (3 values into
// fi), for the resting particles in motion only: one at rest (v = 0) gets no power.
template <typename ForceOf>
double contactPowerWith(const ParticleSystem& ps, std::size_t begin, std::size_t end,
                        ForceOf&& forceOf);

// plane.collideRange(ps, nullptr, restSpeed, begin, end) after the World cleared the range's
// resting flags (World::collideBlock): clears them itself. Groups of 32 particles clear of
// the plane are skipped as there. Needs ps.moreContacts empty.
// With gravity (the sum of the gravity forces' accelerations; null: not wanted), *change
// gets how much the pass changed World::energy (kinetic energy and gravity's potential) of
// the range, for the energy balance.
CollideCounts collidePlane(const PlaneCollider& plane, ParticleSystem& ps, double restSpeed,
                           std::size_t begin, std::size_t end, const double* gravity = nullptr,
                           double* change = nullptr);

namespace detail {
// The contact force of one resting particle (contact k, velocity vi) on its accumulator fi,
// and the flags applyContactForces sets (pressed, sticking).
[[gnu::always_inline]] inline void contactForce(const ParticleState::Contact& k, const double* vi,
                                                double stick2, double* fi, std::uint8_t& pressed,
                                                std::uint8_t& sticking) {
  const double n0 = k.normal[0], n1 = k.normal[1], n2 = k.normal[2];
  const double fn = fi[0] * n0 + fi[1] * n1 + fi[2] * n2;
  pressed = fn < 0.0;
  if (fn >= 0.0) {  // pulled off the surface: no contact force
    sticking = 0;
    return;
  }
  fi[0] -= fn * n0;  // the contact force cancels f_n
  fi[1] -= fn * n1;
  fi[2] -= fn * n2;
  if (!(k.friction > 0.0f)) return;
  // Coulomb friction (applyFriction), limit = mu N with N = -f_n.
  const double limit = k.friction * -fn;
  const double vn = vi[0] * n0 + vi[1] * n1 + vi[2] * n2;
  const double t0 = vi[0] - vn * n0, t1 = vi[1] - vn * n1, t2 = vi[2] - vn * n2;
  const double vt2 = t0 * t0 + t1 * t1 + t2 * t2;
  const double ft2 = fi[0] * fi[0] + fi[1] * fi[1] + fi[2] * fi[2];
  if (vt2 < stick2 && ft2 <= limit * limit) {  // static friction holds
    fi[0] = fi[1] = fi[2] = 0.0;
    sticking = 1;
    return;
  }
  sticking = 0;
  if (vt2 > 0.0) {  // kinetic: mu N against the sliding
    const double s = limit / std::sqrt(vt2);
    fi[0] -= s * t0;
    fi[1] -= s * t1;
    fi[2] -= s * t2;
    return;
  }
  const double len = std::sqrt(ft2);  // not moving: mu N against f_t
  if (len > 0.0) {
    const double s = limit / len;
    fi[0] -= s * fi[0];
    fi[1] -= s * fi[1];
    fi[2] -= s * fi[2];
  }
}

}  // namespace detail

template <typename ForceOf>
double contactPowerWith(const ParticleSystem& ps, std::size_t begin, std::size_t end,
                        ForceOf&& forceOf) {
  const double stick2 = ps.stickSpeed * ps.stickSpeed;
  double power = 0.0;
  for (std::size_t i = begin; i < end; ++i) {
    if (!ps.resting[i]) continue;
    const double* vi = &ps.v[3 * i];
    if (vi[0] == 0.0 && vi[1] == 0.0 && vi[2] == 0.0) continue;
    double f[3], g[3];
    forceOf(i, f);
    g[0] = f[0], g[1] = f[1], g[2] = f[2];
    std::uint8_t pressed = 0, sticking = 0;  // as contactPower puts the flags back
    detail::contactForce(ps.contact[i], vi, stick2, g, pressed, sticking);
    power += (g[0] - f[0]) * vi[0] + (g[1] - f[1]) * vi[1] + (g[2] - f[2]) * vi[2];
  }
  return power;
}

}  // namespace partsim::fast
