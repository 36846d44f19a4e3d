// emitter.h — creates particles over time: `rate` per second from a point, disc or box,
// with velocities in a cone around `direction`, speed and lifetime with variation,
// and per-particle colour and size. Deterministic: each emitter draws from its own PCG32
// stream of the scene seed. Births are spread evenly inside each step (each new particle
// is advanced by the part of the step it has lived), so a jet has no step-rate banding.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "sim/params.h"
#include "sim/random.h"

namespace partsim {

class ParticleSystem;

class Emitter {
 public:
  Emitter(const EmitterParams& p, std::uint64_t seed, std::uint64_t stream);
  // Emits the particles born during [t0, t0 + h); they are placed as of time t0 + h.
  void emit(ParticleSystem& ps, double t0, double h);
  const EmitterParams& params() const { return p_; }

  double seconds = 0.0;
  long long emitted = 0;

 private:
  EmitterParams p_;
  Pcg32 rng_;
  std::array<double, 3> u_{}, w_{};  // basis ⟂ direction
};

// Colour of a particle from its age or speed: a piecewise-linear ramp over `stops`.
struct ColorMap {
  enum class By { Age, Speed, Id } by = By::Age;
  double lo = 0.0, hi = 1.0;  // speed range (m/s) for By::Speed; age uses age/lifetime
  std::vector<std::array<float, 3>> stops;  // at least one
  std::array<float, 3> at(double s) const;  // s in [0, 1], clamped
};

}  // namespace partsim
