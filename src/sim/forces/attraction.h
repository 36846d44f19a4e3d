// attraction.h — n-ary attraction between all pairs of particles (the lecture's
// "attraction" force, with Plummer softening so coincident particles stay finite):
//   f_p = -k m_p m_q l / (|l|² + s²)^{3/2},  l = x_p - x_q,  f_q = -f_p.
// O(n²): meant for the tens-to-thousands of particles of an orbit or cluster demo.
#pragma once

#include "sim/force.h"

namespace partsim {

class Attraction final : public Force {
 public:
  Attraction(double k, double softening) : k_(k), soft2_(softening * softening) {}
  std::string name() const override { return "attraction"; }
  void apply(ParticleSystem& ps) override;
  bool hasPotential() const override { return true; }
  double potentialEnergy(const ParticleSystem& ps) const override;  // -k m_p m_q / sqrt(l²+s²)

 private:
  double k_, soft2_;
};

}  // namespace partsim
