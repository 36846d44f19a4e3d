// flow_system.h — the solver interface for a particle in a flow field: ẋ = Σ g(x, t).
// Wraps the ParticleSystem as a FIRST-order system of dim 3n (positions only), so the
// same integrators (euler, midpoint, rk4, dopri5) trace integral curves. setState sets
// ps.t, so time-dependent fields see each stage's time. After a step the world calls
// syncVelocities() (v = g(x, t)) so traces and colour-by-speed show the flow velocity.
#pragma once

#include <memory>
#include <vector>

#include "sim/particle_system.h"
#include "sim/velocity_field.h"
#include "solvers/ode_system.h"

namespace partsim {

class FlowSystem final : public OdeSystem {
 public:
  explicit FlowSystem(ParticleSystem& ps) : ps_(ps) {}

  void addField(std::unique_ptr<VelocityField> field) { fields_.push_back(std::move(field)); }
  const std::vector<std::unique_ptr<VelocityField>>& fields() const { return fields_; }

  // --- solver interface: state = [x_0 .. x_{n-1}] ---
  std::size_t dim() const override { return 3 * ps_.count(); }
  void getState(double* out) const override;
  void setState(const double* in, double t) override;
  void derivEval(double* out) override;  // Σ g(x, t); zero for pinned particles
  double time() const override { return ps_.t; }

  // v = Σ g(x, t) at the current state (what the particles move with).
  void syncVelocities();

 private:
  ParticleSystem& ps_;
  std::vector<std::unique_ptr<VelocityField>> fields_;
};

}  // namespace partsim
