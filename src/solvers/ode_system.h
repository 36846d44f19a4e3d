// ode_system.h — the solver interface of Witkin & Baraff's particle-system notes:
// the only thing an integrator sees. dim(), getState(), setState(), derivEval().
// A particle system's state is [x_0 .. x_{n-1}, v_0 .. v_{n-1}] (3 doubles each): the first
// half positions, the second half velocities, and derivEval() returns [v, f/m].
// Methods that need the x/v split (symplectic-euler, verlet) rely on that layout only.
#pragma once

#include <cstddef>

namespace partsim {

class OdeSystem {
 public:
  virtual ~OdeSystem() = default;
  virtual std::size_t dim() const = 0;                    // length of the state vector
  virtual void getState(double* out) const = 0;           // copy the state into out[dim()]
  virtual void setState(const double* in, double t) = 0;  // set state and time
  virtual void derivEval(double* out) = 0;                // d(state)/dt at the current state
  virtual double time() const = 0;

  // Optional, for the in-place fast paths (solvers/fast/in_place.h: rk4, symplectic-euler):
  // the two halves of the state as arrays of dim()/2, the second half of derivEval alone, and
  // the time. The reference steps never call them: systems that return nullptr, and every
  // system while the fast paths are off (core/fast_paths.h), are stepped through
  // getState/setState/derivEval, with the same bits.
  virtual double* positions() { return nullptr; }
  virtual double* velocities() { return nullptr; }
  virtual void accelEval(double* /*out*/) {}  // out[dim()/2] = f/m
  virtual void setTime(double /*t*/) {}

  // Whether the run asked to stop (Ctrl-C; core/stop_flag.h): a method that iterates within
  // a step (implicit-euler's CG) polls it and ends the step early; the World then stops.
  virtual bool stopRequested() const { return false; }
};

}  // namespace partsim
