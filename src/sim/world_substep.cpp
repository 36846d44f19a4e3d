// world_substep.cpp — snapshot/restore of a World's state and the retry of an unstable
// frame at halved steps (--substep-on-instability). A snapshot holds every value a step
// reads or writes: the particle arrays (with resting-contact state and the next id), the
// emitters (their random streams and emitted counts) and the step counter. What it leaves
// out is only measured, never read by the simulation: effect timings and call counts, the
// integrators' scratch buffers (fixed-step integrators keep no state between steps) and
// the trail history (recorded after a frame is complete, so never by a retried attempt).
#include <cmath>
#include <type_traits>

#include "core/error.h"
#include "sim/world.h"

namespace partsim {

struct World::Snapshot {
  std::vector<double> x, v, f, mass, invMass, age, lifetime;
  std::vector<float> radius, color;
  std::vector<std::uint64_t> id;
  std::vector<std::int16_t> colorMap;
  std::vector<std::uint8_t> resting, sticking, pressed;
  std::vector<ParticleSystem::Contact> contact;
  double t = 0.0, stickSpeed = 0.0, dt = 0.0;
  bool contactsEnabled = false;
  std::uint64_t nextId = 0;
  std::vector<Emitter> emitters;
  long long steps = 0;
  double lastStep = 0.0;
};

// A new per-particle array in ParticleSystem must be added to the snapshot above (or a
// retried frame would not start from the same state): this fails to compile until then.
// (ParticleSystem::perParticle_, fused_ and fusable_, the force list seen as per-particle
// forces and their fused forms, are not state: they follow forces_, which a step does not
// change; nor are constraints_ and constrained_, one implicit step's scratch, empty between
// steps, and colliders_, the World's own list; nor frictionDrag_, frictionList_ and
// systemStep_, which every step's force evaluation sets; nor p4_ and out4_, scratch of one
// systemProduct call.)
static_assert(sizeof(ParticleSystem) == 640,
              "ParticleSystem changed: add its new state to World::Snapshot (world_substep.cpp) "
              "and update this size");

std::shared_ptr<const World::Snapshot> World::snapshot() const {
  auto s = std::make_shared<Snapshot>();
  const ParticleSystem& ps = particles;
  s->x = ps.x, s->v = ps.v, s->f = ps.f, s->mass = ps.mass, s->invMass = ps.invMass;
  s->age = ps.age, s->lifetime = ps.lifetime, s->radius = ps.radius, s->color = ps.color;
  s->id = ps.id, s->colorMap = ps.colorMap, s->resting = ps.resting, s->sticking = ps.sticking;
  s->pressed = ps.pressed, s->contact = ps.contact;
  s->t = ps.t, s->stickSpeed = ps.stickSpeed, s->contactsEnabled = ps.contactsEnabled;
  s->nextId = ps.nextId();
  s->dt = dt;
  for (const auto& e : emitters) s->emitters.push_back(*e);
  s->steps = steps_;
  s->lastStep = lastStep_;
  return s;
}

void World::restore(const Snapshot& s) {
  ParticleSystem& ps = particles;
  ps.x = s.x, ps.v = s.v, ps.f = s.f, ps.mass = s.mass, ps.invMass = s.invMass;
  ps.age = s.age, ps.lifetime = s.lifetime, ps.radius = s.radius, ps.color = s.color;
  ps.id = s.id, ps.colorMap = s.colorMap, ps.resting = s.resting, ps.sticking = s.sticking;
  ps.pressed = s.pressed, ps.contact = s.contact;
  ps.t = s.t, ps.stickSpeed = s.stickSpeed, ps.contactsEnabled = s.contactsEnabled;
  ps.restoreNextId(s.nextId);
  dt = s.dt;
  for (std::size_t k = 0; k < emitters.size(); ++k) {
    // Keep the measured time; everything else (stream, count) as it was.
    const double seconds = emitters[k]->seconds;
    *emitters[k] = s.emitters[k];
    emitters[k]->seconds = seconds;
  }
  steps_ = s.steps;
  lastStep_ = s.lastStep;
}

int World::advanceToRetrying(double target, int maxHalvings) {
  const double interval = target - particles.t;
  if (integrator->adaptive() || interval <= 0.0) {  // dopri5 chooses its own steps
    advanceTo(target);
    checkStable();
    return 0;
  }
  const auto start = snapshot();
  // The step advanceTo would use, halved exactly: attempt k takes n·2^k equal steps.
  const double n = std::max(1.0, std::ceil(interval / dt - 1e-9));
  const double h0 = interval / n;
  for (int k = 0;; ++k) {
    try {
      if (k > 0) dt = h0 / std::ldexp(1.0, k);
      advanceTo(target);
      checkStable();
      dt = start->dt;
      return k;
    } catch (const UnstableError& e) {
      restore(*start);
      if (k >= maxHalvings)
        throw UnstableError(std::string(e.what()) + " (--substep-on-instability: still unstable " +
                            "after retrying the frame " + std::to_string(k) +
                            " times, down to dt/" + std::to_string(1LL << k) + ")");
    }
  }
}

}  // namespace partsim
