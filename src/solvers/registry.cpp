// registry.cpp — integrators by name: the one table of names, factories and what each needs.
#include "solvers/registry.h"

#include <algorithm>

namespace partsim {
namespace {

struct Entry {
  const char* name;
  std::unique_ptr<Integrator> (*make)(const IntegratorOptions&);
  // Steps any OdeSystem (a first-order ẋ = g(x, t) too); false: needs the particle system's
  // [x | v] state (second-order methods) or its forces and Jacobians (implicit-euler).
  bool firstOrder;
};

// In the order documented (docs/scene-format.md, --integrator's help).
const Entry kIntegrators[] = {
    {"euler", [](const IntegratorOptions&) { return makeEuler(); }, true},
    {"midpoint", [](const IntegratorOptions&) { return makeMidpoint(); }, true},
    {"rk4", [](const IntegratorOptions&) { return makeRungeKutta4(); }, true},
    {"symplectic-euler", [](const IntegratorOptions&) { return makeSymplecticEuler(); }, false},
    {"verlet", [](const IntegratorOptions&) { return makeVelocityVerlet(); }, false},
    {"implicit-euler", [](const IntegratorOptions& o) { return makeImplicitEuler(o); }, false},
    {"dopri5", [](const IntegratorOptions& o) { return makeDormandPrince5(o); }, true},
};

std::vector<std::string> namesWhere(bool (*keep)(const Entry&)) {
  std::vector<std::string> names;
  for (const Entry& e : kIntegrators)
    if (keep(e)) names.emplace_back(e.name);
  return names;
}

}  // namespace

const std::vector<std::string>& integratorNames() {
  static const std::vector<std::string> names = namesWhere([](const Entry&) { return true; });
  return names;
}

const std::vector<std::string>& firstOrderIntegratorNames() {
  static const std::vector<std::string> names =
      namesWhere([](const Entry& e) { return e.firstOrder; });
  return names;
}

const std::vector<std::string>& cgPreconditionerNames() {
  static const std::vector<std::string> names = {"mass", "block-jacobi", "multilevel", "hybrid",
                                                 "v-cycle"};
  return names;
}

std::unique_ptr<Integrator> makeIntegrator(std::string_view name,
                                           const IntegratorOptions& options) {
  const auto* end = std::end(kIntegrators);
  const auto* e =
      std::find_if(std::begin(kIntegrators), end, [&](const Entry& x) { return name == x.name; });
  return e == end ? nullptr : e->make(options);
}

}  // namespace partsim
