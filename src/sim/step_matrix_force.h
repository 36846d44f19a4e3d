// step_matrix_force.h — a force's part of the implicit step matrix, in the form that is
// cheaper than Jacobian products: A = M - h ∂f/∂v - h² ∂f/∂x (Baraff & Witkin 1998, eq. 6,
// symmetric Jacobians), linearised once per step at the current state by prepareImplicit,
// then out += (its part of A)·p per conjugate-gradient iteration, and its 3×3 diagonal blocks
// (6 per particle: xx yy zz xy xz yz) and pairwise edges for the preconditioners.
// Optional: a force with Jacobians may also implement this interface (ParticleSystem finds it
// when the force is added); an implicit method uses the matrix form when every force with
// Jacobians has it, and Jacobian products otherwise.
#pragma once

#include <vector>

#include "solvers/implicit_system.h"

namespace partsim {

class ParticleSystem;

class StepMatrixForce {
 public:
  virtual ~StepMatrixForce() = default;
  // Linearise at the current state for a step of h. kv (may be null): also out += (∂f/∂x)·v,
  // the same sums as Force::addJacobianProducts(ps, ps.v, nullptr, kv, Symmetric).
  virtual void prepareImplicit(const ParticleSystem& ps, double h, double* kv) = 0;
  // Force::apply and prepareImplicit(ps, h, kv) in one pass, for a force with fusedImplicit():
  // ps.f and kv get the same sums as from the two calls.
  virtual bool fusedImplicit() const { return false; }
  virtual void applyAndPrepareImplicit(ParticleSystem& /*ps*/, double /*h*/, double* /*kv*/) {}
  virtual void addSystemProduct(const double* /*p*/, double* /*out*/) const {}
  // The same product on vectors of 4 doubles per particle (x, y, z, then a 0 in p, scratch in
  // out), for a force with systemProductPadded(): a spring reads and writes a particle with one
  // 4-wide load and store (ParticleSystem packs p once for all such forces).
  virtual bool systemProductPadded() const { return false; }
  virtual void addSystemProductPadded(const double* /*p4*/, double* /*out4*/) const {}
  virtual void addDiagonalBlocks(double* /*blocks*/) const {}
  // Its part of A as a graph (ImplicitSystem::systemGraph): pairwise terms appended to edges
  // (true), or, for a force whose part is block-diagonal (blockDiagonalSystem()), none: then
  // addDiagonalBlocks is its whole part.
  virtual bool addSystemEdges(std::vector<SystemEdge>& /*edges*/) const { return false; }
  virtual bool blockDiagonalSystem() const { return false; }
};

}  // namespace partsim
