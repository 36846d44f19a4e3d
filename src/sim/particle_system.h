// particle_system.h — the particles (structure of arrays: x, v, f, mass, inverse mass)
// and the force objects acting on them, exposed to integrators through the solver
// interface (solvers/ode_system.h). derivEval = clear forces, apply every force, gather.
// Pinned particles have inverse mass 0: their acceleration is always zero.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sim/force.h"
#include "solvers/ode_system.h"

namespace partsim {

struct ParticleInit {
  double x[3] = {0, 0, 0};
  double v[3] = {0, 0, 0};
  double mass = 1.0;
  bool pinned = false;
  float radius = 0.02f;
  float color[3] = {1.0f, 1.0f, 1.0f};
  double lifetime = 0.0;       // seconds; 0 = lives forever
  std::int16_t colorMap = -1;  // index into World's colour maps, -1 = use `color`
};

class ParticleSystem final : public OdeSystem {
 public:
  // --- state and per-particle data (3 doubles per particle for x, v, f) ---
  std::vector<double> x, v, f;
  std::vector<double> mass, invMass;
  std::vector<float> radius, color;   // color: rgb per particle
  std::vector<std::uint64_t> id;      // stable for a particle's life, never reused
  std::vector<double> age, lifetime;  // lifetime 0 = forever
  std::vector<std::int16_t> colorMap;
  double t = 0.0;

  // Contact flags set by colliders after a step (1 = resting on some collider); derivEval
  // cancels the inward normal force of resting particles (resting-contact condition).
  std::vector<std::uint8_t> resting;
  std::vector<float> restingNormal;  // 3 per particle, the collider normal when resting

  std::size_t count() const { return mass.size(); }
  std::uint64_t nextId() const { return nextId_; }

  // Appends a particle with a fresh id; returns its index.
  std::size_t add(const ParticleInit& p);
  void reserve(std::size_t n);
  // Removes particles whose flag is set, keeping the order of the others (stable compaction).
  void removeIf(const std::vector<std::uint8_t>& dead);

  // --- force objects ---
  void addForce(std::unique_ptr<Force> force) { forces_.push_back(std::move(force)); }
  const std::vector<std::unique_ptr<Force>>& forces() const { return forces_; }

  // --- solver interface ---
  std::size_t dim() const override { return 6 * count(); }
  void getState(double* out) const override;
  void setState(const double* in, double time) override;
  void derivEval(double* out) override;
  double time() const override { return t; }

  // Clear the force accumulators and apply every force object (steps 1-2 of derivEval).
  void computeForces();

  double kineticEnergy() const;
  double potentialEnergy() const;  // sum over forces that have one

 private:
  std::vector<std::unique_ptr<Force>> forces_;
  std::uint64_t nextId_ = 0;
};

}  // namespace partsim
