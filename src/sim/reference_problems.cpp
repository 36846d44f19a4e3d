#include "sim/reference_problems.h"

#include <algorithm>
#include <cmath>

#include "sim/constraints.h"
#include "sim/forces/attraction.h"
#include "sim/forces/spring.h"
#include "sim/forces/unary.h"

namespace partsim::reference {
namespace {
constexpr double kDragMass = 0.5, kDragK = 0.8;
constexpr double kV0[3] = {3, 12, -1}, kG[3] = {0, -9.81, 0};

// The rotating frame's forces of the Arenstorf problem (reference_problems.h), times m:
// centrifugal, Coriolis and the two attractions. Its potential m U, U = −½(x² + y²) −
// μ'/r1 − μ/r2, makes E the Jacobi integral.
class ArenstorfForce final : public PerParticleForce {
 public:
  std::string name() const override { return "arenstorf"; }
  void applyRange(const ParticleSystem& ps, std::size_t begin, std::size_t end, double,
                  double* f) const override {
    constexpr double mu = kArenstorfMu, mu1 = 1.0 - mu;
    for (std::size_t i = begin; i < end; ++i) {
      const double x = ps.x[3 * i], y = ps.x[3 * i + 1], m = ps.mass[i];
      const double vx = ps.v[3 * i], vy = ps.v[3 * i + 1];
      const double d1 = std::pow((x + mu) * (x + mu) + y * y, 1.5);
      const double d2 = std::pow((x - mu1) * (x - mu1) + y * y, 1.5);
      double* fi = f + 3 * (i - begin);
      fi[0] += m * (x + 2 * vy - mu1 * (x + mu) / d1 - mu * (x - mu1) / d2);
      fi[1] += m * (y - 2 * vx - mu1 * y / d1 - mu * y / d2);
    }
  }
  bool hasPotential() const override { return true; }
  double potentialEnergy(const ParticleSystem& ps) const override {
    constexpr double mu = kArenstorfMu, mu1 = 1.0 - mu;
    double u = 0.0;
    for (std::size_t i = 0; i < ps.count(); ++i) {
      const double x = ps.x[3 * i], y = ps.x[3 * i + 1];
      u += ps.mass[i] *
           (-0.5 * (x * x + y * y) - mu1 / std::hypot(x + mu, y) - mu / std::hypot(x - mu1, y));
    }
    return u;
  }
};

// max over the components of |x − x0| and |v − v0| of particle `i`.
double returnError(const ParticleSystem& ps, std::size_t i, const double* x0, const double* v0) {
  double e = 0.0;
  for (int k = 0; k < 3; ++k)
    e = std::max({e, std::abs(ps.x[3 * i + k] - x0[k]), std::abs(ps.v[3 * i + k] - v0[k])});
  return e;
}

// A planet of mass m at x, v around a pinned sun of mass 1 at the origin, Attraction k.
void buildTwoBody(World& w, double k, double m, const double* x, const double* v) {
  ParticleInit sun;
  sun.mass = 1.0;
  sun.pinned = true;
  w.particles.add(sun);
  ParticleInit planet;
  planet.mass = m;
  std::copy(x, x + 3, planet.x);
  std::copy(v, v + 3, planet.v);
  w.particles.add(planet);
  w.particles.addForce(std::make_unique<Attraction>(k, 0.0));
}

const double kKeplerX0[3] = {1.0 - kKeplerEccentricity, 0, 0};
const double kKeplerV0[3] = {0, std::sqrt((1 + kKeplerEccentricity) / (1 - kKeplerEccentricity)),
                             0};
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
  const double x[3] = {1.0, 0, 0}, v[3] = {0, std::sqrt(kOrbitK * 1.0 / 1.0), 0};
  buildTwoBody(w, kOrbitK, 1e-3, x, v);
}

double orbitRadiusError(const ParticleSystem& ps) {
  return std::abs(std::hypot(ps.x[3], ps.x[4], ps.x[5]) - 1.0);
}

void buildArenstorf(World& w) {
  ParticleInit p;
  p.x[0] = kArenstorfX0;
  p.v[1] = kArenstorfVy0;
  p.mass = 1.0;
  w.particles.add(p);
  w.particles.addForce(std::make_unique<ArenstorfForce>());
}

double arenstorfReturnError(const ParticleSystem& ps) {
  const double x0[3] = {kArenstorfX0, 0, 0}, v0[3] = {0, kArenstorfVy0, 0};
  return returnError(ps, 0, x0, v0);
}

void buildKepler(World& w) { buildTwoBody(w, 1.0, 1.0, kKeplerX0, kKeplerV0); }

double keplerEnergyError(const World& w) {
  return std::abs(w.energy() - kKeplerEnergy) / std::abs(kKeplerEnergy);
}

double keplerReturnError(const ParticleSystem& ps) {
  return returnError(ps, 1, kKeplerX0, kKeplerV0);
}

namespace {
constexpr double kPendulumG = 9.81, kPendulumLength = 1.0, kBeadRadius = 0.8;

ParticleInit at(double x, double y, double mass) {
  ParticleInit p;
  p.x[0] = x;
  p.x[1] = y;
  p.mass = mass;
  return p;
}

void addConstraints(World& w, std::vector<ConstraintDef> defs, ConstraintMethod method) {
  ConstraintParams params;
  params.method = method;
  w.particles.setConstraints(std::make_unique<Constraints>(std::move(defs), params));
}

ConstraintDef pivotAtOrigin(std::size_t a, double length, ConstraintType type) {
  ConstraintDef c;
  c.type = type;
  c.a = a;
  c.length = length;
  return c;
}
}  // namespace

double jacobiSn(double u, double k) {
  double a[16], c[16];
  a[0] = 1.0;
  double b = std::sqrt(1.0 - k * k);
  c[0] = k;
  int n = 0;
  while (n < 15 && std::abs(c[n]) > 1e-16) {
    a[n + 1] = 0.5 * (a[n] + b);
    c[n + 1] = 0.5 * (a[n] - b);
    b = std::sqrt(a[n] * b);
    ++n;
  }
  double phi = std::ldexp(1.0, n) * a[n] * u;
  for (int i = n; i > 0; --i) phi = 0.5 * (phi + std::asin(c[i] / a[i] * std::sin(phi)));
  return std::sin(phi);
}

void buildPendulum(World& w, ConstraintMethod method, double ks) {
  w.particles.addForce(std::make_unique<Gravity>(std::array<double, 3>{0, -kPendulumG, 0}));
  if (ks > 0.0) {
    ParticleInit pivot;
    pivot.pinned = true;
    w.particles.add(at(kPendulumLength, 0.0, 1.0));
    w.particles.add(pivot);
    w.particles.addForce(
        std::make_unique<DampedSprings>(std::vector<SpringDef>{{0, 1, ks, 0.0, kPendulumLength}}));
    return;
  }
  w.particles.add(at(kPendulumLength, 0.0, 1.0));
  addConstraints(w, {pivotAtOrigin(0, kPendulumLength, ConstraintType::Pivot)}, method);
}

double pendulumError(const ParticleSystem& ps) {
  const double k = std::sin(0.25 * 3.141592653589793);
  const double omega = std::sqrt(kPendulumG / kPendulumLength);
  double a = 1.0, b = std::sqrt(1.0 - k * k);  // K(k) = π / (2 AGM(1, √(1 − k²)))
  for (int i = 0; i < 8; ++i) {
    const double mean = 0.5 * (a + b);
    b = std::sqrt(a * b);
    a = mean;
  }
  const double quarter = 3.141592653589793 / (2.0 * a);
  const double theta = 2.0 * std::asin(k * jacobiSn(quarter - omega * ps.t, k));
  const double* x = ps.x.data();
  return std::hypot(x[0] - kPendulumLength * std::sin(theta),
                    x[1] + kPendulumLength * std::cos(theta), x[2]);
}

void buildBead(World& w, ConstraintMethod method) {
  w.particles.addForce(std::make_unique<Gravity>(std::array<double, 3>{0, -kPendulumG, 0}));
  w.particles.add(at(kBeadRadius, kBeadRadius, 0.1));
  ConstraintDef wire = pivotAtOrigin(0, kBeadRadius, ConstraintType::Wire);  // normal z
  wire.point[1] = kBeadRadius;
  addConstraints(w, {wire}, method);
}

double beadOffWire(const ParticleSystem& ps) {
  const double* x = ps.x.data();
  return std::max(std::abs(std::hypot(x[0], x[1] - kBeadRadius, x[2]) - kBeadRadius),
                  std::abs(x[2]));
}

void buildDoublePendulum(World& w, ConstraintMethod method) {
  w.particles.addForce(std::make_unique<Gravity>(std::array<double, 3>{0, -kPendulumG, 0}));
  w.particles.add(at(1.0, 2.0, 1.0));
  w.particles.add(at(2.0, 2.0, 1.0));
  ConstraintDef pivot = pivotAtOrigin(0, 1.0, ConstraintType::Pivot);
  pivot.point[1] = 2.0;
  ConstraintDef rod = pivotAtOrigin(0, 1.0, ConstraintType::Rod);
  rod.b = 1;
  addConstraints(w, {pivot, rod}, method);
}

}  // namespace partsim::reference
