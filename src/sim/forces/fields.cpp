#include "sim/forces/fields.h"

#include <algorithm>
#include <cmath>

#include "core/parallel.h"
#include "sim/particle_system.h"
#include "sim/random.h"

namespace partsim {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

void Vortex::applyRange(const ParticleSystem& ps, std::size_t begin, std::size_t end, double,
                        double* f) const {
  const double* x = ps.x.data() + 3 * begin;
  const double* m = ps.mass.data() + begin;
  for (std::size_t i = 0; i < end - begin; ++i) {
    double r[3] = {x[3 * i] - c_[0], x[3 * i + 1] - c_[1], x[3 * i + 2] - c_[2]};
    const double along = r[0] * a_[0] + r[1] * a_[1] + r[2] * a_[2];
    for (int k = 0; k < 3; ++k) r[k] -= along * a_[k];  // the part ⟂ the axis
    const double d2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + core2_;
    if (d2 == 0.0) continue;  // on the axis with no core: no direction, no force
    const double swirl = m[i] * s_ / d2;
    const double in = m[i] * pull_ / std::sqrt(d2);
    const double t[3] = {a_[1] * r[2] - a_[2] * r[1], a_[2] * r[0] - a_[0] * r[2],
                         a_[0] * r[1] - a_[1] * r[0]};  // â × r
    for (int k = 0; k < 3; ++k) f[3 * i + k] += swirl * t[k] - in * r[k];
  }
}

void PointAttraction::applyRange(const ParticleSystem& ps, std::size_t begin, std::size_t end,
                                 double, double* f) const {
  const double* x = ps.x.data() + 3 * begin;
  const double* m = ps.mass.data() + begin;
  for (std::size_t i = 0; i < end - begin; ++i) {
    const double l[3] = {x[3 * i] - p_[0], x[3 * i + 1] - p_[1], x[3 * i + 2] - p_[2]};
    const double r2 = l[0] * l[0] + l[1] * l[1] + l[2] * l[2] + soft2_;
    if (r2 == 0.0) continue;  // at the point and unsoftened: no direction, no force
    const double s = k_ * m[i] / (r2 * std::sqrt(r2));
    for (int k = 0; k < 3; ++k) f[3 * i + k] -= s * l[k];
  }
}

double PointAttraction::potentialEnergy(const ParticleSystem& ps) const {
  return parallel::sum(ps.count(), parallel::kChunk, [&](std::size_t b, std::size_t end) {
    double e = 0.0;
    for (std::size_t i = b; i < end; ++i) {
      if (ps.invMass[i] == 0.0) continue;  // pinned particles do not move
      double r2 = soft2_;
      for (int k = 0; k < 3; ++k) {
        const double d = ps.x[3 * i + k] - p_[k];
        r2 += d * d;
      }
      if (r2 > 0.0) e -= k_ * ps.mass[i] / std::sqrt(r2);
    }
    return e;
  });
}

Wind::Wind(FieldVec velocity, double k, double turbulence, double scale, std::uint64_t seed,
           std::uint64_t stream)
    : w0_(velocity), k_(k), amp_(turbulence * std::sqrt(2.0 / kModes)) {
  if (turbulence <= 0.0) return;
  Pcg32 rng(seed, stream);
  modes_.resize(kModes);
  for (Mode& md : modes_) {
    // A direction uniform on the sphere (z uniform in [-1, 1], azimuth uniform).
    const double z = rng.symmetric(), phi = 2 * kPi * rng.uniform();
    const double s = std::sqrt(std::max(0.0, 1.0 - z * z));
    const FieldVec d{s * std::cos(phi), s * std::sin(phi), z};
    // Two unit vectors ⟂ d; the polarisation is a random direction in that plane.
    const FieldVec a = std::abs(d[0]) < 0.9 ? FieldVec{1, 0, 0} : FieldVec{0, 1, 0};
    FieldVec u{a[1] * d[2] - a[2] * d[1], a[2] * d[0] - a[0] * d[2], a[0] * d[1] - a[1] * d[0]};
    const double ul = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    for (double& c : u) c /= ul;
    const FieldVec w{d[1] * u[2] - d[2] * u[1], d[2] * u[0] - d[0] * u[2],
                     d[0] * u[1] - d[1] * u[0]};
    const double psi = 2 * kPi * rng.uniform();
    const double kmag = 2 * kPi / scale * rng.uniform(0.5, 2.0);
    for (int c = 0; c < 3; ++c) {
      md.kappa[c] = kmag * d[c];
      md.e[c] = std::cos(psi) * u[c] + std::sin(psi) * w[c];
    }
    md.omega = rng.uniform(0.5, 1.5) * turbulence / scale;
    md.phase = 2 * kPi * rng.uniform();
  }
}

FieldVec Wind::airVelocity(const double* x, double t) const {
  FieldVec w = w0_;
  const double y[3] = {x[0] - w0_[0] * t, x[1] - w0_[1] * t, x[2] - w0_[2] * t};
  for (const Mode& md : modes_) {
    const double s = amp_ * std::sin(md.kappa[0] * y[0] + md.kappa[1] * y[1] + md.kappa[2] * y[2] -
                                     md.omega * t + md.phase);
    for (int c = 0; c < 3; ++c) w[c] += s * md.e[c];
  }
  return w;
}

void Wind::applyRange(const ParticleSystem& ps, std::size_t begin, std::size_t end, double t,
                      double* f) const {
  const double* x = ps.x.data() + 3 * begin;
  const double* v = ps.v.data() + 3 * begin;
  // t: the stage time the integrator set (setState), not the step start
  for (std::size_t i = 0; i < end - begin; ++i) {
    const FieldVec w = airVelocity(&x[3 * i], t);
    for (int c = 0; c < 3; ++c) f[3 * i + c] += k_ * (w[c] - v[3 * i + c]);
  }
}

std::size_t Vortex::grain() const { return parallel::kGrainHeavy; }
std::size_t PointAttraction::grain() const { return parallel::kGrainHeavy; }
std::size_t Wind::grain() const { return parallel::kGrainHeavy; }

}  // namespace partsim
