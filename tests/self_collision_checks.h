// self_collision_checks.h — what the self-collision tests share: the independent check (the
// closest two particles that no spring joins, by an O(n²) search over every pair, written
// apart from the stage: no hash, no rest positions, no thickness) and their scenes' text.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "sim/forces/spring.h"
#include "sim/world.h"

namespace testutil {

using IndexPairs = std::vector<std::pair<std::size_t, std::size_t>>;

// Every pair of particles some spring of the world joins, as (min, max), sorted.
inline IndexPairs springPairs(const partsim::World& w) {
  IndexPairs out;
  for (const auto& f : w.particles.forces())
    if (const auto* s = dynamic_cast<const partsim::DampedSprings*>(f.get()))
      for (const partsim::SpringDef& d : s->springs())
        out.emplace_back(std::min(d.a, d.b), std::max(d.a, d.b));
  std::sort(out.begin(), out.end());
  return out;
}

// The smallest distance between two particles not in `joined`.
inline double closestUnjoined(const partsim::World& w, const IndexPairs& joined) {
  const auto& x = w.particles.x;
  double best = 1e300;
  for (std::size_t i = 0; i < w.particles.count(); ++i)
    for (std::size_t j = i + 1; j < w.particles.count(); ++j) {
      if (std::binary_search(joined.begin(), joined.end(), std::make_pair(i, j))) continue;
      best = std::min(best, std::hypot(x[3 * i] - x[3 * j], x[3 * i + 1] - x[3 * j + 1],
                                       x[3 * i + 2] - x[3 * j + 2]));
    }
  return best;
}

// A scene's head for dropping cloth: implicit-euler at `dt` (CG 1e-6, up to 1000 iterations),
// `duration` s at 30 fps, gravity, a ground plane at y = `ground` (restitution 0, friction 0.5).
inline std::string clothDropHead(double dt, double duration, double ground = 0.0) {
  char buf[512];
  std::snprintf(buf, sizeof buf, R"([scene]
name = "drop"
duration = %.17g
fps = 30
[solver]
integrator = "implicit-euler"
dt = %.17g
cg_tolerance = 1e-6
cg_max_iterations = 1000
[[force]]
type = "gravity"
[[collider]]
type = "plane"
point = [0.0, %.17g, 0.0]
restitution = 0.0
friction = 0.5
)",
                duration, dt, ground);
  return buf;
}

// A [[cloth]] table: nu × nv particles at origin + s u + t v, `mass` kg, the springs of
// scenes/cloth.toml (600, 150 N/m per spring; bend 8 unless given), then `extra` (keys, one
// per line).
inline std::string clothTable(const std::array<double, 3>& o, const std::array<double, 3>& u,
                              const std::array<double, 3>& v, int nu, int nv, double mass,
                              const std::string& extra, double bend = 8.0) {
  char buf[768];
  std::snprintf(buf, sizeof buf, R"([[cloth]]
origin = [%.17g, %.17g, %.17g]
u = [%.17g, %.17g, %.17g]
v = [%.17g, %.17g, %.17g]
resolution = [%d, %d]
mass = %.17g
ks_structural = 600.0
kd_structural = 0.05
ks_shear = 150.0
kd_shear = 0.02
ks_bend = %.17g
kd_bend = 0.005
)",
                o[0], o[1], o[2], u[0], u[1], u[2], v[0], v[1], v[2], nu, nv, mass, bend);
  return buf + extra + "\n";
}

// The keys of a self-colliding cloth 4 cm thick.
inline const std::string kSelfCollision = "self_collision = true\nthickness = 0.04";

}  // namespace testutil
