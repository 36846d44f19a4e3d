// fields.h — force fields (unary forces that depend on position and time ps.t, the
// lecture's "position/time dependent force fields"): vortex, sink/source, wind with
// turbulence, and attraction toward a fixed point. Each adds into every particle's
// accumulator; the formulas are at each class and in docs/scene-format.md.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "sim/force.h"

namespace partsim {

using FieldVec = std::array<double, 3>;

// Swirl around the line through `center` along the unit `axis`. With r the part of
// x − c perpendicular to the axis:
//   f = m S (â × r) / (|r|² + c²)  −  m P r / sqrt(|r|² + c²)
// (S = strength, m²/s²; c = core radius, m; P = inward pull, m/s²). The swirl is zero on
// the axis, peaks at |r| = c with acceleration S/(2c) and decays like S/|r| outside,
// a softened line vortex. The pull tends to P far from the axis.
class Vortex final : public PerParticleForce {
 public:
  Vortex(FieldVec center, FieldVec axis, double strength, double core, double pull)
      : c_(center), a_(axis), s_(strength), core2_(core * core), pull_(pull) {}
  std::string name() const override { return "vortex"; }
  void applyRange(const ParticleSystem& ps, std::size_t begin, std::size_t end, double t,
                  double* f) const override;
  std::size_t grain() const override;  // parallel::kGrainHeavy

 private:
  FieldVec c_, a_;  // a_ unit length
  double s_, core2_, pull_;
};

// Central attraction toward a fixed point p (the lecture's attraction with a fixed
// partner), Plummer-softened so the force is finite at p:
//   f = −k m (x − p) / (|x − p|² + s²)^{3/2},   U = −k m / sqrt(|x − p|² + s²).
// k (m³/s²) is G·M of the fixed partner; k < 0 repels. Used for "point-attraction",
// "sink" (k = strength) and "source" (k = −strength).
class PointAttraction final : public PerParticleForce {
 public:
  PointAttraction(std::string name, FieldVec point, double k, double softening)
      : name_(std::move(name)), p_(point), k_(k), soft2_(softening * softening) {}
  std::string name() const override { return name_; }
  void applyRange(const ParticleSystem& ps, std::size_t begin, std::size_t end, double t,
                  double* f) const override;
  std::size_t grain() const override;  // parallel::kGrainHeavy
  bool hasPotential() const override { return true; }
  double potentialEnergy(const ParticleSystem& ps) const override;

 private:
  std::string name_;
  FieldVec p_;
  double k_, soft2_;
};

// Wind: drag toward the air velocity w(x, t), f = k (w(x, t) − v), with
//   w(x, t) = w₀ + A Σ_j a e_j sin(κ_j · (x − w₀ t) − ω_j t + φ_j),   a = sqrt(2/N),
// N plane-wave modes of turbulence: random unit directions d_j, wave vectors
// κ_j = (2π/L) s_j d_j (s_j in [0.5, 2]), polarisations e_j ⟂ d_j (so each mode, and w,
// is divergence-free), rates ω_j = c_j A / L (c_j in [0.5, 1.5], the eddy turnover rate)
// and phases φ_j, all drawn once from a PCG32 stream of the scene seed. The pattern is
// carried along by the mean wind; its RMS speed is A (`turbulence`), L is `scale`.
// Deterministic and smooth (C^∞) in x and t.
class Wind final : public PerParticleForce {
 public:
  static constexpr int kModes = 8;
  Wind(FieldVec velocity, double k, double turbulence, double scale, std::uint64_t seed,
       std::uint64_t stream);
  std::string name() const override { return "wind"; }
  void applyRange(const ParticleSystem& ps, std::size_t begin, std::size_t end, double t,
                  double* f) const override;
  std::size_t grain() const override;  // parallel::kGrainHeavy
  // The air velocity w(x, t) (what the particles are dragged toward).
  FieldVec airVelocity(const double* x, double t) const;

 private:
  struct Mode {
    FieldVec kappa, e;  // wave vector (1/m), polarisation (unit, ⟂ kappa)
    double omega, phase;
  };
  FieldVec w0_;
  double k_, amp_;
  std::vector<Mode> modes_;  // empty when turbulence = 0
};

}  // namespace partsim
