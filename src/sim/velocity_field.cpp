#include "sim/velocity_field.h"

#include <cmath>

namespace partsim {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

void RotationField::add(const double* x, std::size_t n, double, double* g) const {
  const double w[3] = {omega_ * a_[0], omega_ * a_[1], omega_ * a_[2]};
  for (std::size_t i = 0; i < n; ++i) {
    const double r[3] = {x[3 * i] - c_[0], x[3 * i + 1] - c_[1], x[3 * i + 2] - c_[2]};
    g[3 * i + 0] += w[1] * r[2] - w[2] * r[1];
    g[3 * i + 1] += w[2] * r[0] - w[0] * r[2];
    g[3 * i + 2] += w[0] * r[1] - w[1] * r[0];
  }
}

void DoubleGyreField::add(const double* x, std::size_t n, double t, double* g) const {
  const double e = eps_ * std::sin(omega_ * t);
  const double a = 1.0 - 2.0 * e;
  const double inv = 1.0 / size_;
  for (std::size_t i = 0; i < n; ++i) {
    const double r[3] = {x[3 * i] - o_[0], x[3 * i + 1] - o_[1], x[3 * i + 2] - o_[2]};
    const double xi = (r[0] * ex_[0] + r[1] * ex_[1] + r[2] * ex_[2]) * inv;
    const double eta = (r[0] * ey_[0] + r[1] * ey_[1] + r[2] * ey_[2]) * inv;
    const double f = e * xi * xi + a * xi;
    const double dfdxi = 2.0 * e * xi + a;
    const double u = -kPi * a_ * std::sin(kPi * f) * std::cos(kPi * eta);
    const double v = kPi * a_ * std::cos(kPi * f) * std::sin(kPi * eta) * dfdxi;
    for (int c = 0; c < 3; ++c) g[3 * i + c] += size_ * (u * ex_[c] + v * ey_[c]);
  }
}

void UniformField::add(const double*, std::size_t n, double, double* g) const {
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) g[3 * i + c] += u_[c];
}

}  // namespace partsim
