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
#include "sim/contact_kernels.h"
#include "sim/fast/block_forces.h"
#include "sim/particle_system.h"

namespace partsim::fast {

// The contact forces of the resting particles of [begin, end) into their accumulators f
// (f[3 (i - begin) + k] for particle i), as ps.applyContactForces(begin, end, f): pressed and
// sticking (indexed from begin; ps.pressed.data() + begin, or scratch) get the flags it sets.
// Needs ps.moreContacts empty. With power (null: not wanted), *power gets the power of these
// contact forces, P = Σ f_contact · v over the resting particles in motion, summed as
// contactPower sums it (the same bits: the contact force is the accumulator after the
// kernel minus before it, at the same v).
void contactForces(const ParticleSystem& ps, std::size_t begin, std::size_t end, double* f,
                   std::uint8_t* pressed, std::uint8_t* sticking, double* power = nullptr);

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

// The energy balance's terms of a block that one plane pass measures as it goes
// (collidePlaneBalanced), each summed as BlockForces sums it, so with the same bits:
// - change: how much the pass changed World::energy (as collidePlane's *change);
// - speed2Before, speed2After: Σ |v|² over the block's 3 (end - begin) velocity components
//   before and after the pass, in cg::dot's lanes (element j into lane j mod 8, in order);
//   the drag power is P = -k Σ |v|² (BlockForces::dragPower);
// - contactBefore: the power P = Σ f_contact · v of the contact forces before the pass, with
//   the resting flags and contacts of the last pass (contactPowerWith over the block).
struct PlaneBalance {
  double change = 0.0, speed2Before = 0.0, speed2After = 0.0, contactBefore = 0.0;
};

// collidePlane with the energy balance's terms into out; forces gives each resting particle's
// force (BlockForces::fusedForce: needs fusedForcesOnly(ps)). The terms come from the loops
// that read the block for the pass (the distances, the response), not from passes of their
// own. [begin, end) is at most one tile of BlockForces (kTile particles): contactPowerWith's
// sum over the block is one tile's.
CollideCounts collidePlaneBalanced(const PlaneCollider& plane, ParticleSystem& ps, double restSpeed,
                                   std::size_t begin, std::size_t end, const BlockForces& forces,
                                   PlaneBalance& out);

// Whether every particle of [begin, end) is stuck on the plane (restSpeed > 0): resting on it
// with its contact (the plane's normal and friction, friction > 0), pressed and sticking at
// the last evaluation, at the velocity s = 0.0 n (componentwise: the one respond() leaves a
// stuck particle), 0 <= d < kSurfaceEpsilon above the plane with no coordinate -0.0, and not
// pinned. Needs ps.moreContacts empty.
//
// A block that starts a symplectic-Euler step stuck, under forces of a fused form only
// (gravity, drag: functions of m and v, not of x or t), after a step that started stuck and
// ended stuck, ends this step as it started, bit for bit (World::integrateAndCollideBlocks
// then skips it):
// 1. The forces see (m_i, v_i = s, the contact, resting) only, all as at that earlier step,
//    whose evaluation left every particle pressed and sticking: it took contactForce's
//    static branch, f_i = 0 (exactly +0.0). So does this one, and sets the same flags.
// 2. a = f w = +0 (w > 0), v' = s + h a = s + 0: s_k, or +0 where s_k = -0 (n_k < 0).
//    x' = x + h v' = x + (±0) = x, as no coordinate of x is -0.
// 3. The plane: d as before, 0 <= d < ε: touched, not moved (d < 0 is false). respond():
//    v_N = v'·n = ±0 > -restSpeed, not an impact; rest (±0 < restSpeed), v_N < 0 is false;
//    the contact is written with the plane's normal and friction (as they were); sticking
//    and |v_T|² = 0 < stickSpeed² (= restSpeed², World::prepareContacts): v = max(0, v_N) n
//    = 0.0 n = s. So x, v, resting, sticking, pressed and the contact are unchanged, and the
//    plane counts one contact per particle, none moved.
// 4. The energy balance's terms of the block (BlockForces::power, the plane's energy change)
//    depend on v' (the same at both steps), m and the flags, and x only through x' - x = 0:
//    the same as at the earlier step.
bool stuckOnPlane(const PlaneCollider& plane, const ParticleSystem& ps, double restSpeed,
                  std::size_t begin, std::size_t end);

namespace detail {
// The contact force of one resting particle (contact k, velocity vi) on its accumulator fi,
// and the flags applyContactForces sets (pressed, sticking): the reference's kernel.
[[gnu::always_inline]] inline void contactForce(const ParticleState::Contact& k, const double* vi,
                                                double stick2, double* fi, std::uint8_t& pressed,
                                                std::uint8_t& sticking) {
  contact::oneSurfaceContact(k.normal, k.friction, vi, stick2, fi, pressed, sticking);
}
// The power P = f_contact · v of one resting particle's contact force at velocity vi, f its
// accumulator without the contact force: the accumulator after the kernel minus f, dotted
// with v (ParticleSystem::contactPower's "with minus without"). The flags are scratch.
[[gnu::always_inline]] inline double contactPowerOf(const ParticleState::Contact& k,
                                                    const double* vi, double stick2,
                                                    const double* f) {
  double g[3] = {f[0], f[1], f[2]};
  std::uint8_t pressed = 0, sticking = 0;
  contactForce(k, vi, stick2, g, pressed, sticking);
  return (g[0] - f[0]) * vi[0] + (g[1] - f[1]) * vi[1] + (g[2] - f[2]) * vi[2];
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
    double f[3];
    forceOf(i, f);
    power += detail::contactPowerOf(ps.contact[i], vi, stick2, f);
  }
  return power;
}

}  // namespace partsim::fast
