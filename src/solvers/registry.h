// registry.h — the factory of each integrator file (internal to solvers/).
#pragma once

#include <memory>

#include "solvers/integrator.h"

namespace partsim {

std::unique_ptr<Integrator> makeEuler();
std::unique_ptr<Integrator> makeMidpoint();
std::unique_ptr<Integrator> makeRungeKutta4();
std::unique_ptr<Integrator> makeSymplecticEuler();
std::unique_ptr<Integrator> makeVelocityVerlet();
std::unique_ptr<Integrator> makeImplicitEuler(const IntegratorOptions& options);
std::unique_ptr<Integrator> makeDormandPrince5(const IntegratorOptions& options);

}  // namespace partsim
