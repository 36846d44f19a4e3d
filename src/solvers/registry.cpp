// registry.cpp — integrators by name.
#include "solvers/registry.h"

namespace partsim {

const std::vector<std::string>& integratorNames() {
  static const std::vector<std::string> names = {"euler", "midpoint", "rk4", "symplectic-euler",
                                                 "verlet"};
  return names;
}

std::unique_ptr<Integrator> makeIntegrator(std::string_view name, const IntegratorOptions&) {
  if (name == "euler") return makeEuler();
  if (name == "midpoint") return makeMidpoint();
  if (name == "rk4") return makeRungeKutta4();
  if (name == "symplectic-euler") return makeSymplecticEuler();
  if (name == "verlet") return makeVelocityVerlet();
  return nullptr;
}

}  // namespace partsim
