// world.h — a built scene in motion: the particle system with its force objects, the
// colliders, emitters and colour maps the scene declared (nothing else), and the
// integrator. One step = integrate, collide, age and remove, emit (stage functions below).
// advanceFrame() covers one output-frame interval in equal steps; fillFrame() exports the
// plain arrays the renderer draws. checkStable() is the blow-up guard (exit 3).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/frame.h"
#include "sim/collider.h"
#include "sim/emitter.h"
#include "sim/flow_system.h"
#include "sim/particle_system.h"
#include "solvers/integrator.h"

namespace partsim {

struct EffectTiming {
  std::string kind;  // "force", "field", "collider", "emitter", "integrator"
  std::string name;
  double seconds = 0.0;
  long long count = 0;  // calls, contacts or particles emitted
};

class World {
 public:
  ParticleSystem particles;
  std::vector<std::unique_ptr<Collider>> colliders;
  std::vector<std::unique_ptr<Emitter>> emitters;
  std::vector<ColorMap> colorMaps;
  std::unique_ptr<Integrator> integrator;
  // Set when the scene declares velocity fields: the integrator then advances this
  // first-order system (ẋ = Σ g(x, t), positions only) instead of `particles`, and after
  // each step v = g(x, t). Forces play no part then (validation forbids them).
  std::unique_ptr<FlowSystem> flow;
  double dt = 1e-3;         // requested step; the step used divides the frame interval
  double maxSpeed = 1e4;    // blow-up guard: faster than this is a runaway (m/s)
  double restSpeed = 0.05;  // normal speed under which a contact comes to rest (m/s)

  // Advances to time `target` in n = ceil((target - t)/dt) equal steps, so every output
  // frame lands exactly on its time (a dt that does not divide the frame interval is
  // shortened to the next one that does); returns the step size used.
  // Adaptive integrators (dopri5) instead take the accepted steps they choose, each
  // followed by collisions, ageing and emission, and land exactly on `target` too.
  double advanceTo(double target);
  void step(double h);

  // Throws UnstableError (exit 3) on a NaN/Inf or runaway velocity; cheap: one pass
  // over x and v, called once per output frame.
  void checkStable() const;

  void fillFrame(Frame& frame) const;
  std::vector<EffectTiming> effectTimings() const;
  long long steps() const { return steps_; }
  double energy() const { return particles.kineticEnergy() + particles.potentialEnergy(); }

 private:
  double integrate(double hMax);       // returns the step taken (adaptive: may be < hMax)
  void postStep(double t0, double h);  // collide, age and remove, emit
  void collide();
  void restoreLegalPositions(const double* prev);
  void ageAndRemove(double h);
  void emit(double t0, double h);

  long long steps_ = 0;
  double lastStep_ = 0.0;  // the step last taken, for the guard's message
  double integrateSeconds_ = 0.0;
  std::vector<double> xPrev_;       // kept only when a collider needs the swept path
  std::vector<std::uint8_t> dead_;  // scratch for removal
};

}  // namespace partsim
