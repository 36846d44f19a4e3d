#include "sim/emitter.h"

#include <algorithm>
#include <cmath>

#include "core/color_ramp.h"
#include "core/stopwatch.h"
#include "sim/particle_system.h"

namespace partsim {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

Emitter::Emitter(const EmitterParams& p, std::uint64_t seed, std::uint64_t stream)
    : p_(p), rng_(seed, stream) {
  // An orthonormal basis (u, w) perpendicular to the direction, for the cone and the disc.
  const auto& d = p_.direction;
  const std::array<double, 3> a =
      std::abs(d[0]) < 0.9 ? std::array<double, 3>{1, 0, 0} : std::array<double, 3>{0, 1, 0};
  u_ = {a[1] * d[2] - a[2] * d[1], a[2] * d[0] - a[0] * d[2], a[0] * d[1] - a[1] * d[0]};
  const double ul = std::sqrt(u_[0] * u_[0] + u_[1] * u_[1] + u_[2] * u_[2]);
  for (auto& c : u_) c /= ul;
  w_ = {d[1] * u_[2] - d[2] * u_[1], d[2] * u_[0] - d[0] * u_[2], d[0] * u_[1] - d[1] * u_[0]};
}

void Emitter::emit(ParticleSystem& ps, double t0, double h) {
  Stopwatch sw;
  // Only the part of the step inside the emission window emits.
  const double a = std::max(t0, p_.start), b = std::min(t0 + h, p_.stop);
  if (b <= a) return;
  // Count from the start of the window, not by summing rate·h (which drifts by rounding):
  // by time b exactly floor(rate · (b - start)) particles have been born.
  const auto due = static_cast<long long>(std::floor(p_.rate * (b - p_.start) + 1e-9));
  const long long k = due - emitted;
  const double cosMax = std::cos(p_.spreadDeg * kPi / 180.0);
  for (long long j = 0; j < k; ++j) {
    ParticleInit q;
    // Birth time evenly spread over [a, b); the particle has lived `tau` by t0 + h.
    const double birth = a + (static_cast<double>(j) + 0.5) / static_cast<double>(k) * (b - a);
    const double tau = t0 + h - birth;

    double pos[3] = {p_.position[0], p_.position[1], p_.position[2]};
    if (p_.shape == EmitterShape::Disc) {
      const double r = p_.discRadius * std::sqrt(rng_.uniform()), phi = 2 * kPi * rng_.uniform();
      for (int c = 0; c < 3; ++c) pos[c] += r * (std::cos(phi) * u_[c] + std::sin(phi) * w_[c]);
    } else if (p_.shape == EmitterShape::Box) {
      for (int c = 0; c < 3; ++c) pos[c] += p_.boxHalf[c] * rng_.symmetric();
    }
    // Direction uniform over the spherical cap of half-angle spread around `direction`.
    const double cosT = 1.0 - rng_.uniform() * (1.0 - cosMax);
    const double sinT = std::sqrt(std::max(0.0, 1.0 - cosT * cosT));
    const double phi = 2 * kPi * rng_.uniform();
    const double speed = std::max(0.0, p_.speed + p_.speedJitter * rng_.symmetric());
    for (int c = 0; c < 3; ++c) {
      const double dir =
          cosT * p_.direction[c] + sinT * (std::cos(phi) * u_[c] + std::sin(phi) * w_[c]);
      q.v[c] = speed * dir;
      q.x[c] = pos[c] + q.v[c] * tau;
    }
    q.mass = p_.mass;
    q.lifetime = std::max(1e-6, p_.lifetime + p_.lifetimeJitter * rng_.symmetric());
    q.radius = std::max(1e-5f, p_.size + p_.sizeJitter * static_cast<float>(rng_.symmetric()));
    for (int c = 0; c < 3; ++c) q.color[c] = p_.color[c];
    q.colorMap = static_cast<std::int16_t>(p_.colorMap);
    const std::size_t i = ps.add(q);
    ps.age[i] = tau;
  }
  emitted += k;
  seconds += sw.seconds();
}

std::array<float, 3> ColorMap::at(double s) const { return rampAt(stops, s); }

}  // namespace partsim
