// particle_system.h — the particles and the force objects acting on them, exposed to
// integrators through the solver interface (solvers/ode_system.h), as in Witkin & Baraff's
// notes: derivEval = clear the force accumulators, every force object adds its part, gather
// [v, f/m]. Pinned particles have inverse mass 0: their acceleration is always zero.
// Implicit methods also see the forces and their Jacobians (solvers/implicit_system.h).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/aligned_vector.h"
#include "core/stop_flag.h"
#include "sim/constraints.h"
#include "sim/force.h"
#include "sim/params.h"
#include "sim/particle_state.h"
#include "sim/step_matrix_force.h"
#include "solvers/implicit_system.h"

namespace partsim {

class Collider;
namespace contact {
struct Friction;  // sim/contact_kernels.h
}

// A ParticleSystem is its state (ParticleState: x, v, t and the per-particle attributes,
// plain data) together with the model that acts on it (the force objects and the contact
// settings) and the scratch of one evaluation (the force accumulators f).
class ParticleSystem final : public ImplicitSystem, public ParticleState {
 public:
  // --- per-evaluation scratch: the force accumulators, 3 per particle (not state) ---
  std::vector<double> f;

  // --- settings (model) ---
  // Resting contact: derivEval cancels the inward normal force of a resting particle (the
  // contact force) and applies Coulomb friction with the collider's `friction` as
  // coefficient against the normal force N it cancelled: if the tangential force is within
  // friction·N and the particle is not sliding, it sticks. Set by the World when the scene
  // has colliders; without them no contact code runs.
  double stickSpeed = 1e-3;      // tangential speed (m/s) below which a resting particle may stick
  bool contactsEnabled = false;  // the scene has colliders
  // The scene's colliders can touch a particle more than once (several colliders, or a box):
  // moreContacts is kept, one per particle (World::prepareContacts).
  bool severalContacts = false;
  // Who may ask a run to stop (Ctrl-C; core/stop_flag.h), or null. Polled within a step by
  // the loops that can take long (pairwise attraction, implicit Euler's CG) and by the World
  // after every step.
  const StopFlag* stop = nullptr;
  bool stopRequested() const override { return isStopRequested(stop); }

  // Replaces the state (World::restore); the accumulators follow its particle count.
  void setParticleState(const ParticleState& s) {
    static_cast<ParticleState&>(*this) = s;
    f.resize(x.size());
  }
  const ParticleState& particleState() const { return *this; }
  // Particle i's surfaces after its first this step, or null where the scene keeps none.
  const MoreContacts* moreContactsOf(std::size_t i) const {
    return moreContacts.empty() ? nullptr : &moreContacts[i];
  }

  // Appends a particle with a fresh id; returns its index.
  std::size_t add(const ParticleInit& p);
  void reserve(std::size_t n);
  // Removes particles whose flag is set, keeping the order of the others (stable compaction).
  void removeIf(const std::vector<std::uint8_t>& dead);

  // --- force objects (model) ---
  void addForce(std::unique_ptr<Force> force);
  const std::vector<std::unique_ptr<Force>>& forces() const { return forces_; }
  // Every force is per-particle (force.h: gravity, drag, fields; no springs, no attraction):
  // each particle's derivative depends on its own state alone, so the system can be stepped
  // in independent blocks of particles (sim/fast/particle_block.h).
  // Constraints make the particles they join depend on each other: not separable.
  bool separable() const { return separable_ && !constraintSet_; }

  // --- constraints (model; sim/constraints.h): null unless the scene declares some ---
  void setConstraints(std::unique_ptr<Constraints> c) { constraintSet_ = std::move(c); }
  Constraints* constraints() { return constraintSet_.get(); }
  const Constraints* constraints() const { return constraintSet_.get(); }

  // --- solver interface (solvers/ode_system.h): the state is [x | v] ---
  std::size_t dim() const override { return 6 * count(); }
  void getState(double* out) const override;
  void setState(const double* in, double time) override;
  void derivEval(double* out) override;  // [v, f/m]
  double time() const override { return t; }
  // The two halves of the state in place, for second-order methods (ode_system.h).
  double* positions() override { return x.data(); }
  double* velocities() override { return v.data(); }
  void accelEval(double* out) override;  // f/m: derivEval's second half alone
  void setTime(double time) override { t = time; }

  // Steps 1-3 of derivEval: clear the force accumulators f, every force object adds its
  // part, then the contact forces of resting particles (only with contacts enabled), then,
  // with lagrange constraints, the constraint forces Jᵀλ against all of those.
  void computeForces();
  // The resting-contact forces (Witkin & Baraff's contact force and Coulomb friction, see
  // the settings above) of particles [begin, end), whose accumulators are fBlock
  // (fBlock[3 (i - begin) + k] for particle i). drag: null for explicit evaluations; an
  // implicit step's forceEval passes its per-particle friction-drag coefficients.
  void applyContactForces(std::size_t begin, std::size_t end, double* fBlock,
                          double* drag = nullptr);

  // --- what implicit methods need besides (solvers/implicit_system.h) ---
  std::size_t particleCount() const override { return count(); }
  const double* masses() const override { return mass.data(); }
  const double* inverseMasses() const override { return invMass.data(); }
  void forceEval(double* out) override;  // computeForces(), then copy f
  // Sum of the symmetric Jacobian products of the forces that have them.
  void jacobianProducts(const double* dx, const double* dv, double* out) override;
  // B&W's S: pinned particles lose all three components, pressed and constrained ones the
  // contact normal.
  void filter(double* a) const override;
  // Crossing constraints of an implicit step (implicit_system.h) against the World's
  // colliders, which it hands over here (nullptr or empty: none).
  void setColliders(const std::vector<std::unique_ptr<Collider>>* colliders) {
    colliders_ = colliders;
  }
  std::size_t constrainCrossings(const double* x1, double h, double* dv) override;
  void clearConstraints() override;

  // --- the step matrix, through each force's cached linearisation (step_matrix.cpp) ---
  // Available when every force with Jacobians is a StepMatrixForce (step_matrix_force.h).
  bool prepareSystem(double h, double* stiffnessTimesVelocity = nullptr) override;
  // forceEval, then prepareSystem; where fast paths are on (core/fast_paths.h) and a force is
  // one that can (StepMatrixForce::fusedImplicit), its force and linearisation in one pass.
  bool forceEvalAndPrepare(double h, double* out, double* stiffnessTimesVelocity) override;
  void systemProduct(const double* p, double* out) override;
  // A's diagonal blocks; those of pressed and constrained particles filtered (S B S).
  bool systemDiagonal(double* blocks) override;
  bool systemGraph(std::vector<SystemEdge>& edges, double* node) override;

  double kineticEnergy() const;
  double potentialEnergy() const;  // sum over forces that have one
  // The energy balance (World::EnergyBalance): every force conservative (force.h) and no
  // contact forces; else the power Σ f_nc · v of the forces' non-conservative parts and of
  // the resting-contact forces (normal force and friction) at the current state. Leaves the
  // state, the accumulators and the forces' timers as they were.
  bool conservative() const;
  double nonConservativePower();

 private:
  void applyForces();  // step 2 of derivEval: every force object, timed
  // forceEval's parts before and after the forces: no lagrange constraints (implicit steps
  // cannot keep them), f cleared; then the contact forces with the friction drags, f to out.
  void startForceEval();
  void finishForceEval(double* out);
  bool allStepMatrixForces() const;  // every force with Jacobians has a step-matrix part
  double contactPower();             // Σ f_contact · v of the resting-contact forces (scratch: f)
  void gatherAccelerations(double* a) const;  // a = f/m, 3 per particle
  // The contact forces of resting particle i on several surfaces at once (a corner), its
  // accumulator fi: each surface's normal force, and friction against their sum.
  void applyCornerContact(std::size_t i, double* fi, double* drag);
  // Coulomb friction on resting particle i with accumulator fi (its normal forces already
  // cancelled), limit = mu·N (summed over its surfaces), vt its tangential velocity.
  // Inlined into applyCornerContact (per resting particle and evaluation): as a call it cost
  // 5 % of a scene at rest (docs/bench-history.md). One surface: contact::oneSurfaceContact.
  [[gnu::always_inline]] inline void applyFriction(std::size_t i, double* fi, double limit,
                                                   const double* vt, double* drag);
  // An implicit step's friction drag coefficient of particle i (drag[i]) from what Coulomb
  // friction with limit mu·N did (contact::coulombFriction).
  void setFrictionDrag(std::size_t i, double limit, const contact::Friction& r, double* drag) const;
  // out += scale · c P_t d for the sliding particles (frictionList_): the friction drag's
  // product, -∂f/∂v scaled (jacobianProducts: -1; systemProduct: h).
  void addFrictionDrag(const double* d, double scale, double* out) const;

  std::vector<std::unique_ptr<Force>> forces_;
  std::vector<StepMatrixForce*> stepMatrix_;    // forces_[k] as a StepMatrixForce, or null
  bool separable_ = true;                       // every force is a PerParticleForce
  std::unique_ptr<Constraints> constraintSet_;  // null: no constraint code runs

  // One implicit step's crossing constraints (scratch, empty between steps: not state).
  struct Constraint {
    std::size_t i;
    double n[3];  // the normal whose velocity component is prescribed
  };
  std::vector<Constraint> constraints_;
  std::vector<std::uint8_t> constrained_;  // per particle, 1 while in constraints_
  const std::vector<std::unique_ptr<Collider>>* colliders_ = nullptr;
  // Kinetic friction as a drag for implicit steps (applyContactForces): per particle the
  // coefficient c = mu·N/|v_t| of the last force evaluation (0: none), the particles that
  // have one (gathered by forceEval), and the step prepareSystem was given. Scratch of one
  // step, not state: forceEval at the start of every step sets them.
  std::vector<double> frictionDrag_;
  std::vector<std::size_t> frictionList_;
  double systemStep_ = 0.0;
  // systemProduct's p and the padded forces' sum, 4 doubles per particle (step_matrix_force.h).
  AlignedVector<double> p4_, out4_;
};

}  // namespace partsim
