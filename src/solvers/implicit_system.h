// implicit_system.h — what an implicit method needs beyond the solver interface: the x/v
// split by particle, masses (inverse mass 0 = pinned), the force f(x, v) alone and the
// Jacobian products (∂f/∂x)·dx + (∂f/∂v)·dv at the current state (Baraff & Witkin 1998).
// A particle system implements it; a first-order system (velocity field) does not.
#pragma once

#include <cstddef>

#include "solvers/ode_system.h"

namespace partsim {

class ImplicitSystem : public OdeSystem {
 public:
  // n particles: the state is [x (3n) | v (3n)] as in ode_system.h.
  virtual std::size_t particleCount() const = 0;
  virtual const double* masses() const = 0;         // n values, kg
  virtual const double* inverseMasses() const = 0;  // n values; 0 = pinned
  // f(x, v) at the current state into out[3n], every force included.
  virtual void forceEval(double* out) = 0;
  // out[3n] = (∂f/∂x)·dx + (∂f/∂v)·dv at the current state, summed over the forces that
  // provide Jacobians, in the symmetric form conjugate gradients needs. dx or dv may be
  // null (that term is skipped). Forces without Jacobians add nothing: an implicit method
  // treats them explicitly (only their f enters).
  virtual void jacobianProducts(const double* dx, const double* dv, double* out) = 0;
};

}  // namespace partsim
