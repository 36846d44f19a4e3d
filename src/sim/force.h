// force.h — a force object: knows which particles it influences and adds its
// contribution into their force accumulators (unary: gravity, drag; binary: springs;
// n-ary: attraction). Virtual dispatch happens once per force per evaluation, never
// per particle. Each object times itself, so the run summary can show what it cost.
#pragma once

#include <string>

namespace partsim {

class ParticleSystem;

class Force {
 public:
  virtual ~Force() = default;
  virtual std::string name() const = 0;        // e.g. "gravity", "spring x12"
  virtual void apply(ParticleSystem& ps) = 0;  // f += this force's contribution
  virtual bool hasPotential() const { return false; }
  virtual double potentialEnergy(const ParticleSystem&) const { return 0.0; }

  double seconds = 0.0;  // wall time spent in apply(), for the summary
  long long calls = 0;
};

}  // namespace partsim
