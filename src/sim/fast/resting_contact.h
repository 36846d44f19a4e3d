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

// plane.collideRange(ps, nullptr, restSpeed, begin, end) after the World cleared the range's
// resting flags (World::collideBlock): clears them itself. Groups of 32 particles clear of
// the plane are skipped as there. Needs ps.moreContacts empty.
CollideCounts collidePlane(const PlaneCollider& plane, ParticleSystem& ps, double restSpeed,
                           std::size_t begin, std::size_t end);

}  // namespace partsim::fast
