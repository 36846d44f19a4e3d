#include "sim/model_draw.h"

#include <algorithm>
#include <cmath>

#include "sim/particle_system.h"

namespace partsim {

std::array<float, 3> StrainColors::at(double strain, double range,
                                      const std::array<float, 3>& neutral) {
  const double s = std::clamp(strain / range, -1.0, 1.0);
  const std::array<float, 3>& end = s >= 0.0 ? kStretched : kCompressed;
  const float w = static_cast<float>(std::abs(s));
  std::array<float, 3> c{};
  for (int k = 0; k < 3; ++k) c[k] = (1.0f - w) * neutral[k] + w * end[k];
  return c;
}

void SpringLines::fill(const ParticleSystem& ps, TrailDraw& out) const {
  out.points.clear();
  out.colors.clear();
  out.offsets.assign(1, 0);
  out.fade = false;
  out.width = p_.width;
  const double* x = ps.x.data();
  for (const SpringDef& s : springs_) {
    std::array<float, 3> rgb = p_.color;
    if (p_.byStrain && s.rest > 0.0) {
      const double* a = &x[3 * s.a];
      const double* b = &x[3 * s.b];
      const double len = std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
      rgb = StrainColors::at((len - s.rest) / s.rest, p_.strainRange, p_.color);
    }
    for (const std::size_t i : {s.a, s.b}) {
      for (int k = 0; k < 3; ++k) out.points.push_back(static_cast<float>(x[3 * i + k]));
      out.colors.insert(out.colors.end(), rgb.begin(), rgb.end());
    }
    out.offsets.push_back(static_cast<std::uint32_t>(out.points.size() / 3));
  }
}

void ParticleArrows::fill(ParticleSystem& ps, std::vector<ArrowDraw>& out) const {
  out.clear();
  std::vector<double> saved;
  if (p_.quantity == ArrowQuantity::Force) {
    saved = ps.f;  // the accumulators are scratch of the last evaluation: put back below
    std::fill(ps.f.begin(), ps.f.end(), 0.0);
    for (const auto& force : ps.forces()) force->apply(ps);  // untimed: not a step's evaluation
  }
  const std::vector<double>& q = p_.quantity == ArrowQuantity::Force ? ps.f : ps.v;
  for (const std::size_t i : p_.particles) {
    ArrowDraw a;
    for (int k = 0; k < 3; ++k) {
      a.tail[k] = static_cast<float>(ps.x[3 * i + k]);
      a.tip[k] = static_cast<float>(ps.x[3 * i + k] + p_.scale * q[3 * i + k]);
    }
    a.color = p_.color;
    a.width = p_.width;
    out.push_back(a);
  }
  if (p_.quantity == ArrowQuantity::Force) ps.f = std::move(saved);
}

}  // namespace partsim
