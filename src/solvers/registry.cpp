// registry.cpp — integrators by name.
#include "solvers/registry.h"

namespace partsim {

const std::vector<std::string>& integratorNames() {
  static const std::vector<std::string> names = {
      "euler", "midpoint", "rk4", "symplectic-euler", "verlet", "implicit-euler", "dopri5"};
  return names;
}

const std::vector<std::string>& cgPreconditionerNames() {
  static const std::vector<std::string> names = {"mass", "block-jacobi", "multilevel"};
  return names;
}

std::unique_ptr<Integrator> makeIntegrator(std::string_view name,
                                           const IntegratorOptions& options) {
  if (name == "euler") return makeEuler();
  if (name == "midpoint") return makeMidpoint();
  if (name == "rk4") return makeRungeKutta4();
  if (name == "symplectic-euler") return makeSymplecticEuler();
  if (name == "verlet") return makeVelocityVerlet();
  if (name == "implicit-euler") return makeImplicitEuler(options);
  if (name == "dopri5") return makeDormandPrince5(options);
  return nullptr;
}

}  // namespace partsim
