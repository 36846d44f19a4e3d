#include "sim/cloth.h"

#include <algorithm>
#include <cmath>

#include "sim/particle_system.h"

namespace partsim {

ClothBuild buildCloth(ParticleSystem& ps, const ClothParams& p) {
  ClothBuild out;
  const int nu = p.nu, nv = p.nv;
  out.first = ps.count();
  out.count = static_cast<std::size_t>(nu) * static_cast<std::size_t>(nv);
  std::vector<std::uint8_t> pinned(out.count, 0);
  for (const GridCoord& c : p.pins)
    pinned[static_cast<std::size_t>(c[1]) * static_cast<std::size_t>(nu) +
           static_cast<std::size_t>(c[0])] = 1;

  ParticleInit init;
  init.mass = p.mass / static_cast<double>(out.count);
  init.radius = p.radius;
  std::copy(p.color.begin(), p.color.end(), init.color);
  ps.reserve(ps.count() + out.count);
  for (int j = 0; j < nv; ++j) {
    const double t = static_cast<double>(j) / (nv - 1);
    for (int i = 0; i < nu; ++i) {
      const double s = static_cast<double>(i) / (nu - 1);
      for (int k = 0; k < 3; ++k) init.x[k] = p.origin[k] + s * p.u[k] + t * p.v[k];
      init.pinned = pinned[static_cast<std::size_t>(j) * static_cast<std::size_t>(nu) +
                           static_cast<std::size_t>(i)] != 0;
      ps.add(init);
    }
  }

  const auto at = [&](int i, int j) {
    return out.first + static_cast<std::size_t>(j) * static_cast<std::size_t>(nu) +
           static_cast<std::size_t>(i);
  };
  const auto spring = [&](std::vector<SpringDef>& list, const ClothSpringParams& k, std::size_t a,
                          std::size_t b) {
    double l2 = 0.0;
    for (int c = 0; c < 3; ++c) {
      const double d = ps.x[3 * a + c] - ps.x[3 * b + c];
      l2 += d * d;
    }
    list.push_back({a, b, k.ks, k.kd, std::sqrt(l2)});  // rest = initial distance
  };
  const auto wanted = [](const ClothSpringParams& k) { return k.ks > 0.0 || k.kd > 0.0; };

  if (wanted(p.structural))
    for (int j = 0; j < nv; ++j)
      for (int i = 0; i < nu; ++i) {
        if (i + 1 < nu) spring(out.structural, p.structural, at(i, j), at(i + 1, j));
        if (j + 1 < nv) spring(out.structural, p.structural, at(i, j), at(i, j + 1));
      }
  if (wanted(p.shear))
    for (int j = 0; j + 1 < nv; ++j)
      for (int i = 0; i + 1 < nu; ++i) {
        spring(out.shear, p.shear, at(i, j), at(i + 1, j + 1));
        spring(out.shear, p.shear, at(i + 1, j), at(i, j + 1));
      }
  if (wanted(p.bend))
    for (int j = 0; j < nv; ++j)
      for (int i = 0; i < nu; ++i) {
        if (i + 2 < nu) spring(out.bend, p.bend, at(i, j), at(i + 2, j));
        if (j + 2 < nv) spring(out.bend, p.bend, at(i, j), at(i, j + 2));
      }

  // Two triangles per cell (a, b, c) and (a, c, d) with a = (i, j), b = (i+1, j),
  // c = (i+1, j+1), d = (i, j+1): (b - a) × (c - a) ∝ u × v, so every triangle is
  // counter-clockwise seen from the front. The diagonal alternates like a checkerboard so
  // the mesh has no preferred direction when it folds.
  out.triangles.reserve(6 * static_cast<std::size_t>(nu - 1) * static_cast<std::size_t>(nv - 1));
  const auto local = [&](int i, int j) { return static_cast<std::uint32_t>(j * nu + i); };
  for (int j = 0; j + 1 < nv; ++j)
    for (int i = 0; i + 1 < nu; ++i) {
      const std::uint32_t a = local(i, j), b = local(i + 1, j), c = local(i + 1, j + 1),
                          d = local(i, j + 1);
      if ((i + j) % 2 == 0)
        out.triangles.insert(out.triangles.end(), {a, b, c, a, c, d});
      else
        out.triangles.insert(out.triangles.end(), {a, b, d, b, c, d});
    }
  return out;
}

const std::vector<std::string>& clothPinSetNames() {
  static const std::vector<std::string> names = {
      "corners",     "top-corners", "bottom-corners", "left-corners", "right-corners", "top-edge",
      "bottom-edge", "left-edge",   "right-edge",     "edges",        "top-center",    "center"};
  return names;
}

bool clothPinSet(const std::string& name, int nu, int nv, std::vector<GridCoord>& out) {
  const int r = nu - 1, t = nv - 1;  // right column, top row
  const auto row = [&](int j) {
    for (int i = 0; i < nu; ++i) out.push_back({i, j});
  };
  const auto column = [&](int i) {
    for (int j = 0; j < nv; ++j) out.push_back({i, j});
  };
  if (name == "corners")
    out.insert(out.end(), {{0, 0}, {r, 0}, {0, t}, {r, t}});
  else if (name == "top-corners")
    out.insert(out.end(), {{0, t}, {r, t}});
  else if (name == "bottom-corners")
    out.insert(out.end(), {{0, 0}, {r, 0}});
  else if (name == "left-corners")
    out.insert(out.end(), {{0, 0}, {0, t}});
  else if (name == "right-corners")
    out.insert(out.end(), {{r, 0}, {r, t}});
  else if (name == "top-edge")
    row(t);
  else if (name == "bottom-edge")
    row(0);
  else if (name == "left-edge")
    column(0);
  else if (name == "right-edge")
    column(r);
  else if (name == "edges")
    row(0), row(t), column(0), column(r);
  else if (name == "top-center")
    out.push_back({r / 2, t});
  else if (name == "center")
    out.push_back({r / 2, t / 2});
  else
    return false;
  return true;
}

}  // namespace partsim
