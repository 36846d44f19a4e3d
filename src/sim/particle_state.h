// particle_state.h — the state of a particle system, as plain copyable data: the phase-space
// point of Witkin & Baraff's particle notes (positions x and velocities v, 3 doubles per
// particle, and the time t), the per-particle attributes that travel with a particle while
// emitters add and remove them (mass, radius, colour, id, age, lifetime), and the contact
// state the colliders leave for the next step. Everything a step reads and writes is here,
// nothing else is: copying a ParticleState is a snapshot, assigning it back is a restore.
// The model (force objects, colliders, settings) and per-evaluation scratch (the force
// accumulators) live in ParticleSystem, not here.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace partsim {

struct ParticleState {
  double t = 0.0;
  std::vector<double> x, v;            // 3 per particle
  std::vector<double> mass, invMass;   // inverse mass 0 = pinned
  std::vector<float> radius, color;    // color: rgb per particle
  std::vector<std::uint64_t> id;       // stable for a particle's life, never reused
  std::uint64_t nextId = 0;            // the id the next added particle gets
  std::vector<double> age, lifetime;   // lifetime 0 = forever
  std::vector<std::int16_t> colorMap;  // index into World::colorMaps, -1: its own colour

  // Resting contact, set by the colliders after each step (sim/collider.h) and read by the
  // contact forces of the next (ParticleSystem::applyContactForces).
  struct Contact {
    float normal[3] = {0, 0, 0};
    float friction = 0.0f;
  };
  // A particle may rest on several surfaces at once (a floor and two walls: a box's corner):
  // the surfaces after the first of the step, up to kMax of them (the first distinct ones).
  struct MoreContacts {
    static constexpr int kMax = 2;
    float normal[kMax][3] = {};
    float friction[kMax] = {};
    std::uint8_t count = 0;  // surfaces held: normal[0 .. count)
  };
  static constexpr int kMaxSurfaces = 1 + MoreContacts::kMax;
  std::vector<std::uint8_t> resting;   // 1 = resting on a collider this step
  std::vector<std::uint8_t> sticking;  // 1 = static friction held at the last evaluation
  std::vector<Contact> contact;        // valid where resting: its first surface
  // Valid where resting, one per particle, only in scenes whose colliders can touch a particle
  // more than once (several colliders, or a box); empty otherwise (ParticleSystem::
  // severalContacts).
  std::vector<MoreContacts> moreContacts;
  // Bit 0 set = resting and pushed into its first surface at the last force evaluation (the
  // contact force was needed), bit k into surface moreContacts.normal[k - 1]: implicit
  // methods keep the velocity change along those normals at 0 (their filter). Non-zero =
  // pressed into some surface.
  std::vector<std::uint8_t> pressed;

  // Particle contacts ([collisions], sim/particle_contacts.h): the impulses the contact pass
  // ended the last step with, keyed by the ids of the two particles (a < b; surface q of
  // collider k is b = kColliderKey - (8 k + q)), sorted by (a, b). They warm-start the next
  // step's pass. Keyed by ids, not indices: removing dead emitted particles shifts indices
  // but never ids.
  struct ContactImpulse {
    std::uint64_t a = 0, b = 0;
    double normal = 0.0;     // accumulated normal impulse, N·s (>= 0)
    double tangent[3] = {};  // accumulated friction impulse, N·s
  };
  static constexpr std::uint64_t kColliderKey = ~std::uint64_t{0};
  std::vector<ContactImpulse> contactImpulses;

  std::size_t count() const { return mass.size(); }
};

}  // namespace partsim
