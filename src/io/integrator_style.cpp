#include "io/integrator_style.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "io/image_draw.h"

namespace partsim {

const std::vector<IntegratorStyle>& integratorStyles() {
  static const std::vector<IntegratorStyle> styles = {
      {"euler", {0xD5, 0x5E, 0x00}, Marker::Circle},                   // vermillion
      {"midpoint", {0xE6, 0x9F, 0x00}, Marker::TriangleUp},            // orange
      {"rk4", {0x00, 0x72, 0xB2}, Marker::Square},                     // blue
      {"symplectic-euler", {0x00, 0x9E, 0x73}, Marker::TriangleDown},  // bluish green
      {"verlet", {0xCC, 0x79, 0xA7}, Marker::Diamond},                 // reddish purple
      {"implicit-euler", {0x56, 0xB4, 0xE9}, Marker::Pentagon},        // sky blue
      {"dopri5", {0xA8, 0x8E, 0x00}, Marker::Ring},                    // yellow, darkened
  };
  return styles;
}

IntegratorStyle integratorStyle(std::string_view name) {
  for (const IntegratorStyle& s : integratorStyles())
    if (s.name == name) return s;
  return {name, {0x80, 0x80, 0x80}, Marker::Circle};
}

std::string hexColor(const std::array<std::uint8_t, 3>& rgb) {
  char b[8];
  std::snprintf(b, sizeof b, "#%02x%02x%02x", rgb[0], rgb[1], rgb[2]);
  return b;
}

int gnuplotPointType(Marker m) {
  // Indexed by Marker, in its order: Circle, Square, TriangleUp, TriangleDown, Diamond,
  // Pentagon, Ring.
  constexpr int kTypes[] = {7, 5, 9, 11, 13, 15, 6};
  return kTypes[static_cast<int>(m)];
}

namespace {

// The marker's outline as a polygon of unit circumradius (y down), or empty for the round ones.
std::vector<std::array<double, 2>> outline(Marker m) {
  const auto regular = [](int n, double start) {
    std::vector<std::array<double, 2>> p;
    for (int k = 0; k < n; ++k) {
      const double a = start + 2 * std::numbers::pi * k / n;
      p.push_back({std::cos(a), std::sin(a)});
    }
    return p;
  };
  const double up = -std::numbers::pi / 2;  // y grows downwards
  switch (m) {
    case Marker::Square:
      return regular(4, std::numbers::pi / 4);
    case Marker::TriangleUp:
      return regular(3, up);
    case Marker::TriangleDown:
      return regular(3, -up);
    case Marker::Diamond:
      return regular(4, up);
    case Marker::Pentagon:
      return regular(5, up);
    default:
      return {};
  }
}

// Point-in-polygon by the crossing number (Shimrat, CACM 1962, algorithm 112).
bool inside(const std::vector<std::array<double, 2>>& poly, double x, double y) {
  bool in = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const auto& a = poly[i];
    const auto& b = poly[j];
    if ((a[1] > y) != (b[1] > y) && x < (b[0] - a[0]) * (y - a[1]) / (b[1] - a[1]) + a[0]) in = !in;
  }
  return in;
}

}  // namespace

void drawMarker(Image& img, int cx, int cy, int r, Marker m,
                const std::array<std::uint8_t, 3>& rgb) {
  if (r <= 0) return;
  const auto poly = outline(m);
  const double rr = static_cast<double>(r);
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx) {
      // The pixel's centre in units of the circumradius.
      const double u = dx / rr, v = dy / rr, d = std::hypot(u, v);
      const bool on =
          poly.empty() ? d <= 1.0 && (m != Marker::Ring || d >= 2.0 / 3.0) : inside(poly, u, v);
      if (on) fillRect(img, {cx + dx, cy + dy, 1, 1}, rgb);
    }
}

}  // namespace partsim
