#include "sim/reference_problems.h"

#include <algorithm>
#include <cmath>

#include "sim/forces/attraction.h"
#include "sim/forces/spring.h"
#include "sim/forces/unary.h"

namespace partsim::reference {
namespace {
constexpr double kDragMass = 0.5, kDragK = 0.8;
constexpr double kV0[3] = {3, 12, -1}, kG[3] = {0, -9.81, 0};
}  // namespace

void buildSpring(World& w, double kd) {
  ParticleInit anchor;
  anchor.pinned = true;
  w.particles.add(anchor);
  ParticleInit p;
  p.x[0] = kSpringRest + kSpringAmplitude;
  p.mass = 1.0;
  w.particles.add(p);
  w.particles.addForce(std::make_unique<DampedSprings>(
      std::vector<SpringDef>{{1, 0, kSpringOmega * kSpringOmega, kd, kSpringRest}}));
}

double springError(const ParticleSystem& ps, double kd) {
  const double w0 = kSpringOmega, a = kSpringAmplitude;
  const double t = ps.t, g = kd / 2, wd = std::sqrt(w0 * w0 - g * g);
  const double decay = std::exp(-g * t), b = g * a / wd;
  const double x = kSpringRest + decay * (a * std::cos(wd * t) + b * std::sin(wd * t));
  const double v = -a * (w0 * w0 / wd) * decay * std::sin(wd * t);
  double e = std::max(std::abs(ps.x[3] - x), std::abs(ps.v[3] - v) / w0);
  for (int k : {4, 5}) e = std::max({e, std::abs(ps.x[k]), std::abs(ps.v[k])});
  return e;
}

void buildDrag(World& w) {
  ParticleInit p;
  std::copy(kV0, kV0 + 3, p.v);
  p.mass = kDragMass;
  w.particles.add(p);
  w.particles.addForce(std::make_unique<Gravity>(std::array<double, 3>{kG[0], kG[1], kG[2]}));
  w.particles.addForce(std::make_unique<ViscousDrag>(kDragK));
}

double dragError(const ParticleSystem& ps) {
  const double t = ps.t, tau = kDragMass / kDragK, decay = std::exp(-t / tau);
  double e = 0.0;
  for (int c = 0; c < 3; ++c) {
    const double vinf = kG[c] * tau;
    const double v = vinf + (kV0[c] - vinf) * decay;
    const double x = vinf * t + (kV0[c] - vinf) * tau * (1 - decay);
    e = std::max({e, std::abs(ps.x[c] - x), std::abs(ps.v[c] - v)});
  }
  return e;
}

void buildOrbit(World& w) {
  ParticleInit sun;
  sun.mass = 1.0;
  sun.pinned = true;
  w.particles.add(sun);
  ParticleInit planet;
  planet.mass = 1e-3;
  planet.x[0] = 1.0;
  planet.v[1] = std::sqrt(kOrbitK * sun.mass / 1.0);
  w.particles.add(planet);
  w.particles.addForce(std::make_unique<Attraction>(kOrbitK, 0.0));
}

double orbitRadiusError(const ParticleSystem& ps) {
  return std::abs(std::hypot(ps.x[3], ps.x[4], ps.x[5]) - 1.0);
}

}  // namespace partsim::reference
