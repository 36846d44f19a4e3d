// unary.h — unary forces, acting on every particle independently:
// gravity f += m g, viscous drag f -= k v.
#pragma once

#include <array>

#include "sim/force.h"
#include "sim/step_matrix_force.h"

namespace partsim {

class Gravity final : public PerParticleForce, public StepMatrixForce {
 public:
  explicit Gravity(std::array<double, 3> g) : g_(g) {}
  std::string name() const override { return "gravity"; }
  void applyRange(const ParticleSystem& ps, std::size_t begin, std::size_t end, double t,
                  double* f) const override;
  bool hasPotential() const override { return true; }
  double potentialEnergy(const ParticleSystem& ps) const override;  // -sum m g·x
  const std::array<double, 3>& g() const { return g_; }
  // Constant force: both Jacobians are zero, nothing to add, no part of the step matrix.
  bool hasJacobians() const override { return true; }
  void prepareImplicit(const ParticleSystem&, double, double*) override {}
  bool blockDiagonalSystem() const override { return true; }

 private:
  std::array<double, 3> g_;
};

class ViscousDrag final : public PerParticleForce, public StepMatrixForce {
 public:
  explicit ViscousDrag(double k) : k_(k) {}
  std::string name() const override { return "drag"; }
  void applyRange(const ParticleSystem& ps, std::size_t begin, std::size_t end, double t,
                  double* f) const override;
  double k() const { return k_; }
  bool hasJacobians() const override { return true; }  // ∂f/∂x = 0, ∂f/∂v = -k I
  void addJacobianProducts(const ParticleSystem& ps, const double* dx, const double* dv,
                           double* out, JacobianForm form) const override;
  // Its part of the step matrix: h k I.
  void prepareImplicit(const ParticleSystem& ps, double h, double* kv) override;
  void addSystemProduct(const double* p, double* out) const override;
  void addDiagonalBlocks(double* blocks) const override;
  bool blockDiagonalSystem() const override { return true; }

 private:
  double k_;
  double hk_ = 0.0;
  std::size_t n_ = 0;
};

}  // namespace partsim
