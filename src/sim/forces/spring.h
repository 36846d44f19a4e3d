// spring.h — damped springs between particle pairs (binary force), the lecture's
//   f_a = -[ks(|l| - r) + kd (l̇·l)/|l|] l/|l|,  f_b = -f_a,  l = x_a - x_b.
// One object holds all springs of a kind, so dispatch is per kind, not per spring.
#pragma once

#include <cstddef>
#include <vector>

#include "sim/force.h"

namespace partsim {

struct SpringDef {
  std::size_t a = 0, b = 0;
  double ks = 0.0, kd = 0.0, rest = 0.0;
};

class DampedSprings final : public Force {
 public:
  explicit DampedSprings(std::vector<SpringDef> springs) : springs_(std::move(springs)) {}
  std::string name() const override;
  void apply(ParticleSystem& ps) override;
  bool hasPotential() const override { return true; }
  double potentialEnergy(const ParticleSystem& ps) const override;  // sum ks/2 (|l|-r)²
  const std::vector<SpringDef>& springs() const { return springs_; }

 private:
  std::vector<SpringDef> springs_;
};

}  // namespace partsim
