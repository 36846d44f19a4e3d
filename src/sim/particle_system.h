// particle_system.h — the particles (structure of arrays: x, v, f, mass, inverse mass)
// and the force objects acting on them, exposed to integrators through the solver
// interface (solvers/ode_system.h). derivEval = clear forces, apply every force, gather.
// Pinned particles have inverse mass 0: their acceleration is always zero. Implicit
// methods also see the forces and their Jacobians (solvers/implicit_system.h).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sim/force.h"
#include "sim/params.h"
#include "solvers/implicit_system.h"

namespace partsim {

class Collider;

class ParticleSystem final : public ImplicitSystem {
 public:
  // --- state and per-particle data (3 doubles per particle for x, v, f) ---
  std::vector<double> x, v, f;
  std::vector<double> mass, invMass;
  std::vector<float> radius, color;   // color: rgb per particle
  std::vector<std::uint64_t> id;      // stable for a particle's life, never reused
  std::vector<double> age, lifetime;  // lifetime 0 = forever
  std::vector<std::int16_t> colorMap;
  double t = 0.0;

  // Resting contact, set by colliders after each step: derivEval cancels the inward normal
  // force of a resting particle (the contact force) and applies Coulomb friction with the
  // collider's `friction` as coefficient against the normal force N it cancelled: if the
  // tangential force is within friction·N and the particle is not sliding, it sticks.
  struct Contact {
    float normal[3] = {0, 0, 0};
    float friction = 0.0f;
  };
  std::vector<std::uint8_t> resting;   // 1 = resting on a collider this step
  std::vector<std::uint8_t> sticking;  // 1 = static friction held at the last derivEval
  std::vector<Contact> contact;        // valid where resting
  // 1 = resting and pushed into the surface at the last force evaluation (the contact force
  // was needed): implicit methods keep its normal velocity change at 0 (filter).
  std::vector<std::uint8_t> pressed;
  double stickSpeed = 1e-3;      // tangential speed (m/s) below which a resting particle may stick
  bool contactsEnabled = false;  // set by the World when the scene has colliders

  std::size_t count() const { return mass.size(); }
  std::uint64_t nextId() const { return nextId_; }
  void restoreNextId(std::uint64_t next) { nextId_ = next; }  // World::restore only

  // Appends a particle with a fresh id; returns its index.
  std::size_t add(const ParticleInit& p);
  void reserve(std::size_t n);
  // Removes particles whose flag is set, keeping the order of the others (stable compaction).
  void removeIf(const std::vector<std::uint8_t>& dead);

  // --- force objects ---
  void addForce(std::unique_ptr<Force> force);
  const std::vector<std::unique_ptr<Force>>& forces() const { return forces_; }
  // Every force is per-particle (force.h: gravity, drag, fields; no springs, no attraction):
  // each particle's derivative depends on its own state alone, so the system can be stepped
  // in independent blocks of particles (sim/particle_block.h).
  bool separable() const;

  // --- solver interface ---
  std::size_t dim() const override { return 6 * count(); }
  void getState(double* out) const override;
  void setState(const double* in, double time) override;
  void derivEval(double* out) override;
  double time() const override { return t; }
  double* positions() override { return x.data(); }
  double* velocities() override { return v.data(); }
  void accelEval(double* out) override;  // computeForces(), then f/m
  void setTime(double time) override { t = time; }

  // --- what implicit methods need besides (implicit_system.h) ---
  std::size_t particleCount() const override { return count(); }
  const double* masses() const override { return mass.data(); }
  const double* inverseMasses() const override { return invMass.data(); }
  void forceEval(double* out) override;  // computeForces(), then copy f
  // Sum of the symmetric Jacobian products of the forces that have them.
  void jacobianProducts(const double* dx, const double* dv, double* out) override;
  // The step matrix through each force's cached linearisation (force.h), when every force
  // with Jacobians provides one.
  bool prepareSystem(double h, double* stiffnessTimesVelocity = nullptr) override;
  void systemProduct(const double* p, double* out) override;
  // A's diagonal blocks; those of pressed and constrained particles filtered (S B S).
  bool systemDiagonal(double* blocks) override;
  bool systemGraph(std::vector<SystemEdge>& edges, double* node) override;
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

  // Clear the force accumulators and apply every force object (steps 1-2 of derivEval).
  void computeForces();
  // The same for particles [begin, end) of a separable system only, at time t, into the
  // accumulators fBlock (fBlock[3 (i - begin) + k] for particle i; ps.f and ps.t are not
  // touched). Each force's time is added to seconds[k] (not to the force: blocks may run on
  // several threads at once, the caller adds them up); seconds may be null: not timed. A
  // force's `calls` counts the blocks starting at 0, so it counts whole-system evaluations.
  // Forces with a fused form (see fusedAccel) are applied in one loop, the same bits.
  void computeForces(std::size_t begin, std::size_t end, double t, double* fBlock, double* seconds);
  // The accelerations f/m of particles [begin, end) into a (a[3 (i - begin) + k]) in one
  // loop, when the system has one or two forces, each with a fused form (force.h), and
  // none of these particles rests on a collider: the same operations in the same order as
  // computeForces(begin, end, ...) and the gather f · (1/m), so the same bits. The loop's
  // time is shared equally among the forces in seconds (null: not timed). Returns false,
  // having done nothing, otherwise.
  bool fusedAccel(std::size_t begin, std::size_t end, double* a, double* seconds);
  // The resting-contact forces: cancel inward normal force, Coulomb friction (see above).
  // In parallel over ranges; the second form: particles [begin, end) with accumulators fBlock.
  void applyContactForces();
  void applyContactForces(std::size_t begin, std::size_t end, double* fBlock);

  double kineticEnergy() const;
  double potentialEnergy() const;  // sum over forces that have one

 private:
  // out += scale · c P_t d for the sliding particles (frictionList_): the friction drag's
  // product, -∂f/∂v scaled (jacobianProducts: -1; systemProduct: h).
  void addFrictionDrag(const double* d, double scale, double* out) const;
  std::vector<std::unique_ptr<Force>> forces_;
  std::vector<PerParticleForce*> perParticle_;  // forces_[k] as a per-particle force, or null
  std::vector<PerParticleForce::Fused> fused_;  // forces_[k]'s fused form (Kind::None: none)
  bool fusable_ = false;                        // one or two forces, all with a fused form
  // The fused loop over [begin, end): the forces into out, or with gather f/m; false if not
  // fusable_.
  bool fused(std::size_t begin, std::size_t end, bool gather, double* out, double* seconds);
  std::uint64_t nextId_ = 0;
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
  // systemProduct's p and the padded forces' sum, 4 doubles per particle (force.h).
  std::vector<double> p4_, out4_;

  // computeForces, and with frictionDrags (forceEval: an implicit step) the drags above.
  void evaluateForces(bool frictionDrags);
};

}  // namespace partsim
