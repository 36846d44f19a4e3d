// world_substep.cpp — snapshot/restore of a World's state and the retry of an unstable
// frame at halved steps (--substep-on-instability). A snapshot is a copy of the state: the
// particles' ParticleState (sim/particle_state.h), the emitters (their random streams and
// emitted counts), cloth self-collision's resting marks, the step counter and what the integrator
// keeps between steps (Integrator::history: implicit-euler's last Δv, its warm start). What it
// leaves out is the model (forces, colliders, settings: a step does not change them) and what is
// only measured, never read by the simulation: effect timings and call counts, the integrators'
// scratch buffers and the trail history (recorded after a frame is complete, so never by a
// retried attempt).
#include <cmath>

#include "core/error.h"
#include "sim/world.h"

namespace partsim {

struct World::Snapshot {
  ParticleState particles;
  std::vector<Emitter> emitters;          // their random streams and emitted counts
  std::vector<std::uint32_t> clothMarks;  // cloth self-collision's resting marks, if any
  double dt = 0.0;
  long long steps = 0;
  double lastStep = 0.0;
  EnergyBalance balance;                               // when tracked
  std::vector<std::vector<double>> integratorHistory;  // Integrator::history (warm start)
};

std::shared_ptr<const World::Snapshot> World::snapshot() const {
  auto s = std::make_shared<Snapshot>();
  s->particles = particles.particleState();
  for (const auto& e : emitters) s->emitters.push_back(*e);
  if (selfCollision) s->clothMarks = selfCollision->restingMarks();
  s->dt = dt;
  s->steps = steps_;
  s->lastStep = lastStep_;
  if (balance_) s->balance = *balance_;
  s->integratorHistory = integrator->history();
  return s;
}

void World::restore(const Snapshot& s) {
  particles.setParticleState(s.particles);
  for (std::size_t k = 0; k < emitters.size(); ++k) {
    // Keep the measured time; everything else (stream, count) as it was.
    const double seconds = emitters[k]->seconds;
    *emitters[k] = s.emitters[k];
    emitters[k]->seconds = seconds;
  }
  if (selfCollision) selfCollision->setRestingMarks(s.clothMarks);
  dt = s.dt;
  steps_ = s.steps;
  lastStep_ = s.lastStep;
  if (balance_) *balance_ = s.balance;
  integrator->restoreHistory(s.integratorHistory);
  stuck_.clear();          // the blocks' stuck steps speak of the state before
  startFromPass_ = false;  // and their balance terms too: the next step computes its start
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
