// world.h — a built scene in motion: the particle system with its force objects, the
// colliders, emitters and colour maps the scene declared (nothing else), and the
// integrator. One step = integrate, collide, age and remove, emit (stage functions below).
// With [collisions] particles = true, "collide" is the particle contact stage
// (sim/particle_contacts.h), which then also owns the particles' contacts with the colliders.
// advanceFrame() covers one output-frame interval in equal steps; fillFrame() exports the
// plain arrays the renderer draws. checkStable() is the blow-up guard (exit 3).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/frame.h"
#include "sim/cloth.h"
#include "sim/cloth_self_collision.h"
#include "sim/collider.h"
#include "sim/emitter.h"
#include "sim/flow_system.h"
#include "sim/model_draw.h"
#include "sim/particle_contacts.h"
#include "sim/particle_system.h"
#include "sim/trails.h"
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
  // One per [[cloth]]: its particle range and triangles, exported as a MeshDraw each frame
  // (empty: no mesh work at all). Cloth particles are permanent (see `permanent`).
  std::vector<ClothMesh> cloths;
  // Only when a [[cloth]] has self_collision = true: a stage before the colliders (pushes
  // and impulses) and after them (resting contacts on the cloth).
  std::unique_ptr<ClothSelfCollision> selfCollision;
  std::vector<SphereDraw> shownSpheres;  // sphere colliders with `show = true`, drawn as is
  std::vector<BoxDraw> shownBoxes;       // box colliders with `show = true`
  std::vector<PlaneDraw> shownPlanes;    // plane colliders with `show = true` (finite patches)
  // Particles [0, permanent) are the scene's fixed ones ([[particle]], [[particles]],
  // [[cloth]], built before any emitted particle): they never die, so removal (stable
  // compaction of the dead emitted particles after them) never shifts their indices, and
  // springs and cloth meshes may refer to them by index.
  std::size_t permanent = 0;
  std::unique_ptr<TrailHistory> trails;  // only when the scene asks for trails
  // Draw the constraints (rods, pivots' strings, wires) as opaque lines, a trail layer of
  // their own (only in scenes with constraints; [constraints] show).
  bool showConstraints = true;
  float trailWidth = 2.0f;
  // The model drawn ([render] springs, arrows; sim/model_draw.h): null unless the scene asks.
  std::unique_ptr<SpringLines> springLines;
  std::unique_ptr<ParticleArrows> arrows;
  std::unique_ptr<Integrator> integrator;
  // Set when the scene declares [collisions] particles = true: every particle is a solid
  // sphere of its radius, and this stage replaces the colliders' point collisions and
  // resting-contact forces (null: no contact code runs, nothing is allocated).
  std::unique_ptr<ParticleContacts> particleContacts;
  // Set when the scene declares velocity fields: the integrator then advances this
  // first-order system (ẋ = Σ g(x, t), positions only) instead of `particles`, and after
  // each step v = g(x, t). Forces play no part then (validation forbids them).
  std::unique_ptr<FlowSystem> flow;
  double dt = 1e-3;         // requested step; the step used divides the frame interval
  double maxSpeed = 1e4;    // blow-up guard: faster than this is a runaway (m/s)
  double restSpeed = 0.05;  // normal speed under which a contact comes to rest (m/s)
  // Where the blocks may, they gather the energy balance's terms in the loops of the step
  // (integrateAndCollideBlocks); false: in passes of their own (BlockForces::power), the
  // same sums, which tests compare bit for bit.
  bool balanceInPass = true;
  // Whether the last step gathered the balance's terms in the loops of the step.
  bool balanceGatheredInPass() const { return startFromPass_; }

  // Advances to time `target` in n = ceil((target - t)/dt) equal steps, so every output
  // frame lands exactly on its time (a dt that does not divide the frame interval is
  // shortened to the next one that does); returns the step size used.
  // Adaptive integrators (dopri5) instead take the accepted steps they choose, each
  // followed by collisions, ageing and emission, and land exactly on `target` too.
  // Polls the stop flag (setStopFlag) after every step: a request ends the frame with
  // InterruptedError (a frame of 1e9 steps, or one step of hours, stops within a step or,
  // for pairwise attraction and CG, within a tile or an iteration).
  double advanceTo(double target);
  void step(double h);
  // Who may ask this world to stop (Ctrl-C; core/stop_flag.h), or null (never asked).
  void setStopFlag(const StopFlag* flag) { particles.stop = flag; }

  // Throws UnstableError (exit 3) on a NaN/Inf or runaway velocity; cheap: one pass
  // over x and v, called once per output frame.
  void checkStable() const;

  // Exports this moment's particles (and mesh, trail, spring and arrow layers) for drawing;
  // records the trail history when the scene has trails.
  void fillFrame(Frame& frame);
  // The moving part of a frame only: time, positions, colours, radii and cloth meshes;
  // trails, constraint lines and shown colliders stay as they are, and no trail history is
  // recorded (the sub-frames of motion blur, app/pipeline.cpp).
  void fillMoving(Frame& frame) const;
  std::array<float, 3> particleColor(std::size_t i) const;  // its colour map applied
  std::vector<EffectTiming> effectTimings() const;
  long long steps() const { return steps_; }
  double energy() const { return particles.kineticEnergy() + particles.potentialEnergy(); }

  // The energy balance (docs/notes-sim.md#energy-balance): the exact motion keeps
  // E(t) - E(0) - W_nc(t) = 0, where W_nc is the work of the non-conservative forces (drag,
  // wind, vortex, spring damping, resting contacts and friction) plus the energy the
  // collision stage changed, so what the balance shows is the numerical error. The force
  // work is the trapezoidal rule over each step, h/2 (P(start) + P(end before collisions)),
  // P = Σ f_nc·v (second order); the collisions' part is the energy change across the stage.
  struct EnergyBalance {
    double forceWork = 0.0;      // ∫ Σ f_nc·v dt
    double collisionWork = 0.0;  // Σ over steps of E(after collisions) - E(before)
    double power = 0.0;          // P at the current state, when powerValid
    bool powerValid = false;
    double work() const { return forceWork + collisionWork; }
  };
  // Starts tracking the balance; a no-op (nothing allocated, nothing runs) where W_nc is
  // zero by construction (conservative forces, no collision stage) or where the energy is
  // not conserved by the model (emitters add and remove particles, velocity fields set v).
  void trackEnergyBalance();
  const EnergyBalance* energyBalance() const { return balance_.get(); }
  // Whether E(t) - E(0) - W_nc(t) is a numerical error here: no emitters, no velocity fields.
  bool energyBalanceMeaningful() const { return emitters.empty() && !flow; }

  // --substep-on-instability (sim/world_substep.cpp): advanceTo(target) and checkStable();
  // when the guard fires, the frame is retried from the state at its start with the step
  // halved, up to maxHalvings times (then the last UnstableError is thrown). Returns the
  // halvings the frame needed (0: none). Adaptive integrators are not retried.
  int advanceToRetrying(double target, int maxHalvings);
  // Everything a step changes (particles, emitters with their random streams, the step
  // counter), so a retried frame is bit-identical to one that ran at the smaller step.
  struct Snapshot;
  std::shared_ptr<const Snapshot> snapshot() const;
  void restore(const Snapshot& s);

  // Particles per block when a separable system is stepped in blocks (see step()): the
  // block's state (6 KB), the integrator's buffers (rk4: 15 KB) and the collision pass stay
  // in the L1 cache from the force loop to the collider (docs/notes-sim.md#block-size).
  static constexpr std::size_t kBlock = 128;
  // The forces and the collider are timed (for the run summary) on every kTimedEvery-th
  // block only, and their seconds scaled up by the particle count: a clock read can cost as
  // much as a force pass over a small block (docs/notes-sim.md#sampled-timers).
  static constexpr std::size_t kTimedEvery = 8;
  // Whether step() goes block by block: every force per-particle (ParticleSystem::
  // separable), a fixed-step explicit integrator (Integrator::stepsBlockwise), at most one
  // collider (corners need all colliders over all particles; with particle contacts the
  // colliders are the contact stage's, after the blocks), no velocity fields, no cloth
  // self-collision.
  bool steppedInBlocks() const;
  // Whether the blocks can also track the energy balance (balance_): the collisions run in
  // the blocks (no particle contacts) and every potential is gravity's
  // (fast::rangeEnergy), so each block adds its power and its energy change.
  bool balanceInBlocks() const;
  // Block steps skipped so far as stuck on the plane (integrateAndCollideBlocks).
  long long skippedBlocks() const { return skippedBlocks_; }

 private:
  double integrate(double hMax);  // returns the step taken (adaptive: may be < hMax)
  // integrate() and postStep() adding the step's work to balance_ (when tracked).
  double integrateTracked(double hMax);
  void postStepTracked(double t0, double h);
  // The stages after the integration that change x or v: collisions, contacts, and the
  // projection onto constraints (Lagrange constraint forces do no work on the exact motion).
  bool hasCollisionStage() const;
  // One step of a separable system, block by block: integrate a block, collide it, next.
  // The same arithmetic per particle as integrate() + collide(), in one pass over memory.
  // Runs of consecutive blocks go to the thread pool (parallel.h): blocks are independent
  // and each has fixed bounds, so the result does not depend on the thread count.
  void integrateAndCollideBlocks(double h);
  // cloth self-collision, collide (unless done block by block), the cloth's resting
  // contacts, age and remove, emit
  void postStep(double t0, double h, bool collided = false);
  void collide(double h);
  void throwIfStopRequested() const;  // InterruptedError naming the step and time
  // checkStable's message for particle i: step or initial state, its x and v, its speed
  // unless not finite, the effects acting on it and a hint.
  std::string instabilityMessage(std::size_t i, bool finite) const;
  static std::string instabilityHint(const std::string& integratorName,
                                     const std::vector<const Force*>& involved);
  // Adds the step's work from blockBalance_ to b (integrateAndCollideBlocks, step h; inPass:
  // the terms were gathered in the plane's pass, each block's start power its own).
  void addBlockBalance(EnergyBalance& b, double h, bool inPass);
  // stuck_[k] after block k's step on particles [begin, end) (integrateAndCollideBlocks).
  void markStuck(std::size_t k, const CollideCounts& counts, bool startStuck,
                 const PlaneCollider& plane, std::size_t begin, std::size_t end);
  // plane: the collider when it is a plane and particles touch it at one point each (the
  // fast layer's pass, sim/fast/resting_contact.h, which with gravity, the sum of the gravity
  // forces' accelerations, also puts the energy change it made into *change), else null.
  CollideCounts collideBlock(std::size_t begin, std::size_t end, const double* prev,
                             const PlaneCollider* plane, const double* gravity, double* change);
  void restoreLegalPositions(const double* prev);
  // The contact settings of a step with colliders: the sticking speed, contacts on, and room
  // for several surfaces per particle where the colliders can give them (severalContacts).
  void prepareContacts();
  void ageAndRemove(double h);
  void emit(double t0, double h);
  // The cloth meshes; removes from the sphere list the particles of cloths drawn as a
  // mesh only (the other particles keep their order).
  void exportCloth(Frame& frame) const;
  void fillParticles(Frame& frame) const;  // time, positions, colours, radii
  // The constraints as lines: rods x_a–x_b, pivots point–x_a, wires as circles of 64 segments.
  void exportConstraints(Frame& frame) const;

  long long steps_ = 0;
  double lastStep_ = 0.0;  // the step last taken, for the guard's message
  double integrateSeconds_ = 0.0;
  std::vector<double> xPrev_;       // kept only when a collider needs the swept path
  std::vector<std::uint8_t> dead_;  // scratch for removal
  // Per-thread integrator copies and blocks for integrateAndCollideBlocks (a cache, no state:
  // the fixed-step explicit methods keep nothing between steps).
  struct BlockWorkers;
  std::shared_ptr<BlockWorkers> blockWorkers_;
  // Per block, the energy balance's power at the start and at the end of the step and the
  // energy its collisions changed (scratch of integrateAndCollideBlocks, when tracked).
  std::vector<double> blockBalance_;
  // Whether the last step gathered the terms in the plane's pass (integrateAndCollideBlocks):
  // blockBalance_[4 k + 2] then holds block k's drag power after its collisions, which the
  // next step's start power adds to its evaluation's contact power.
  bool startFromPass_ = false;
  // Per block, whether its last step ended stuck on the plane (fast::stuckOnPlane) and
  // whether it also started so (integrateAndCollideBlocks skips it while it stays so), and
  // the blocks skipped so far.
  static constexpr std::uint8_t kEndedStuck = 1, kStartedStuck = 2;
  std::vector<std::uint8_t> stuck_;
  long long skippedBlocks_ = 0;
  long long blockEvals_ = 0;  // evaluations per step of the last block step that ran one
  std::unique_ptr<EnergyBalance> balance_;  // trackEnergyBalance(); null: not tracked
};

}  // namespace partsim
