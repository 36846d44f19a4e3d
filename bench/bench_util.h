// bench_util.h — what the plain benchmark programs share: a wall clock, medians, and the
// Markdown rows scripts/bench.sh collects into the results table (lines starting "| ").
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "scene/scene_spec.h"
#include "scene/world_builder.h"
#include "sim/forces/spring.h"
#include "solvers/implicit_euler.h"

namespace partsim::bench {

inline double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

inline double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n == 0 ? 0.0 : n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// A World with `count` particles placed in a box by [[particles]], gravity and drag k, and
// `extra` TOML appended (colliders, ...).
inline std::unique_ptr<World> particleWorld(long long count, const std::string& integrator,
                                            double dt, double k, const std::string& extra = "") {
  const std::string text = "[scene]\nname = \"bench\"\n[solver]\nintegrator = \"" + integrator +
                           "\"\ndt = " + std::to_string(dt) +
                           "\n[[particles]]\ncount = " + std::to_string(count) +
                           "\nmin = [-1.0, 0.5, -1.0]\nmax = [1.0, 2.0, 1.0]\nmass = 0.01\n"
                           "velocity_jitter = 2.0\n[[force]]\ntype = \"gravity\"\n"
                           "[[force]]\ntype = \"drag\"\nk = " +
                           std::to_string(k) + "\n" + extra;
  return buildWorld(parseSceneText(text, "bench.toml"));
}

// All digits of v (std::to_string would print 1e-10 as 0.000000).
inline std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// The material of the cloth rows, 0.5 kg on nu × nu particles: spring constants per spring
// scaled with the grid (ks ∝ nu - 1, so every size is the same material; 64² has
// ks_structural = 200 N/m).
inline std::string clothMaterial(int nu) {
  const double scale = (nu - 1) / 63.0;
  return "resolution = [" + std::to_string(nu) + ", " + std::to_string(nu) +
         "]\nmass = 0.5\nks_structural = " + num(200.0 * scale) +
         "\nkd_structural = " + num(0.05 * scale) + "\nks_shear = " + num(300.0 * scale) +
         "\nkd_shear = " + num(0.02 * scale) + "\nks_bend = " + num(20.0 * scale) +
         "\nkd_bend = " + num(0.005 * scale) + "\n";
}

// A World of one [[cloth]] (its keys in `cloth`) under gravity, implicit Euler at dt = 1/60
// with CG tolerance `cgTol` and up to 1000 iterations.
inline std::unique_ptr<World> implicitClothWorld(const std::string& cloth, double cgTol) {
  const std::string text =
      "[scene]\nname = \"cloth\"\n[solver]\nintegrator = \"implicit-euler\"\ndt = " +
      num(1.0 / 60) + "\ncg_tolerance = " + num(cgTol) + "\ncg_max_iterations = 1000\n[[cloth]]\n" +
      cloth + "[[force]]\ntype = \"gravity\"\n";
  return buildWorld(parseSceneText(text, "cloth.toml"));
}

// The cloth of the cloth rows: 1 m × 1 m, horizontal at y = 1, nu × nu particles, 0.5 kg,
// structural + shear + bend springs (clothMaterial), the four corners pinned, gravity,
// implicit Euler at dt = 1/60 with CG tolerance `cgTol`.
inline std::unique_ptr<World> clothWorld(int nu, double cgTol) {
  return implicitClothWorld(
      "origin = [-0.5, 1.0, 0.5]\nu = [1.0, 0.0, 0.0]\nv = [0.0, 0.0, -1.0]\n" + clothMaterial(nu) +
          "pins = [\"corners\"]\n",
      cgTol);
}

// The stiff cloth of issue 18's rows: 2 m × 2 m, horizontal at y = 1, nu × nu particles, 1 kg,
// ks 2000/500/50 N/m per spring (structural/shear/bend; kd 0.05/0.02/0.005 N·s/m), two corners
// pinned (the top ones, [0, nu−1] and [nu−1, nu−1]), gravity, implicit Euler at dt = 1/60 with
// CG tolerance `cgTol`.
inline std::unique_ptr<World> stiffClothWorld(int nu, double cgTol) {
  return implicitClothWorld(
      "origin = [-1.0, 1.0, 1.0]\nu = [2.0, 0.0, 0.0]\nv = [0.0, 0.0, -2.0]\n"
      "resolution = [" +
          std::to_string(nu) + ", " + std::to_string(nu) +
          "]\nmass = 1.0\nks_structural = 2000.0\nkd_structural = 0.05\n"
          "ks_shear = 500.0\nkd_shear = 0.02\nks_bend = 50.0\nkd_bend = "
          "0.005\npins = [\"top-corners\"]\n",
      cgTol);
}

// The cloth of the self-collision rows: the cloth of clothWorld (1 m square, nu × nu, the same
// material), unpinned, standing on a corner 0.8 m above a ground plane (turned 45° in its
// plane, the plane 3° from vertical), so it falls, piles onto itself and topples, as
// scenes/cloth-fold.toml; with self_collision at a thickness of one grid spacing, or without.
inline std::unique_ptr<World> clothFoldWorld(int nu, bool selfCollision) {
  const std::string text =
      "[scene]\nname = \"fold\"\n[solver]\nintegrator = \"implicit-euler\"\ndt = " + num(1.0 / 60) +
      "\ncg_tolerance = 1e-4\ncg_max_iterations = 1000\n[[cloth]]\norigin = [0.0, 0.8, 0.0]\n"
      "u = [0.70711, 0.70614, -0.03701]\nv = [-0.70711, 0.70614, -0.03701]\n" +
      clothMaterial(nu) +
      (selfCollision ? "self_collision = true\nthickness = " + num(1.0 / (nu - 1)) + "\n" : "") +
      "[[force]]\ntype = \"gravity\"\n[[collider]]\ntype = \"plane\"\nrestitution = 0.0\n"
      "friction = 0.5\n";
  return buildWorld(parseSceneText(text, "fold.toml"));
}

// Mean |l/r - 1| over a world's structural springs (the grid links).
inline double structuralStrain(const World& w) {
  double sum = 0.0;
  std::size_t n = 0;
  const auto& x = w.particles.x;
  for (const auto& f : w.particles.forces()) {
    const auto* s = dynamic_cast<const DampedSprings*>(f.get());
    if (!s || s->name().find("structural") == std::string::npos) continue;
    for (const SpringDef& d : s->springs()) {
      double l2 = 0.0;
      for (int c = 0; c < 3; ++c)
        l2 += (x[3 * d.a + c] - x[3 * d.b + c]) * (x[3 * d.a + c] - x[3 * d.b + c]);
      sum += std::abs(std::sqrt(l2) / d.rest - 1.0);
      ++n;
    }
  }
  return n ? sum / static_cast<double>(n) : 0.0;
}

}  // namespace partsim::bench
