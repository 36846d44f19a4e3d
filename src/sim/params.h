// params.h — the plain parameters of the sim's building blocks (a particle, a collider's
// contact, an emitter, a cloth): what a scene file says about each, as data, before anything
// is built. The scene layer fills them (scene/scene_spec.h); the sim builds from them.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace partsim {

struct ParticleInit {
  double x[3] = {0, 0, 0};
  double v[3] = {0, 0, 0};
  double mass = 1.0;
  bool pinned = false;
  float radius = 0.02f;
  float color[3] = {1.0f, 1.0f, 1.0f};
  double lifetime = 0.0;       // seconds; 0 = lives forever
  std::int16_t colorMap = -1;  // index into World's colour maps, -1 = use `color`
};

struct ContactParams {
  double restitution = 0.5;  // k_r in [0, 1]
  double friction = 0.0;     // tangential velocity loss in [0, 1]
};

// [collisions]: particles as solid spheres of their radius (sim/particle_contacts.h).
struct ParticleContactParams {
  double restitution = 0.5;  // between particles, in [0, 1]
  double friction = 0.3;     // between particles, Coulomb coefficient in [0, 1]
  int iterations = 10;       // sweeps of the contact and the position passes
};

enum class EmitterShape { Point, Disc, Box };

struct EmitterParams {
  EmitterShape shape = EmitterShape::Point;
  std::array<double, 3> position{0, 0, 0};
  double discRadius = 0.1;                       // shape = disc: radius, in the plane ⟂ direction
  std::array<double, 3> boxHalf{0.1, 0.1, 0.1};  // shape = box: half extents
  double rate = 100.0;                           // particles per second
  std::array<double, 3> direction{0, 1, 0};      // unit
  double spreadDeg = 10.0;                       // cone half-angle
  double speed = 5.0, speedJitter = 0.0;         // speed ± speedJitter (uniform)
  double lifetime = 3.0, lifetimeJitter = 0.0;
  double mass = 0.001;
  float size = 0.02f, sizeJitter = 0.0f;  // drawing radius ± jitter
  std::array<float, 3> color{1, 1, 1};
  int colorMap = -1;                 // index into the world's colour maps, -1: `color`
  double start = 0.0, stop = 1e300;  // emission window, seconds
};

struct ClothSpringParams {
  double ks = 0.0, kd = 0.0;  // N/m, N·s/m, per spring
};

// Grid coordinate (i, j): i = 0 .. nu-1 along u, j = 0 .. nv-1 along v. Reading the grid as
// a picture with u pointing right and v pointing up, `origin` is the bottom-left corner.
using GridCoord = std::array<int, 2>;

struct ClothParams {
  std::array<double, 3> origin{-0.5, 1.0, 0.5};
  std::array<double, 3> u{1.0, 0.0, 0.0}, v{0.0, 0.0, -1.0};
  int nu = 20, nv = 20;
  double mass = 0.5;                             // total, kg, spread evenly over the particles
  float radius = 0.01f;                          // drawing radius of the particles (if shown)
  std::array<float, 3> color{0.8f, 0.2f, 0.2f};  // particle colour (if shown)
  ClothSpringParams structural{400.0, 0.05}, shear{100.0, 0.02}, bend{20.0, 0.005};
  std::vector<GridCoord> pins;  // distinct grid coordinates of pinned particles
  // Self-collision (sim/cloth_self_collision.h): unjoined particles stay `thickness` apart.
  bool selfCollision = false;
  double thickness = 0.0;  // m; 0: twice `radius`
};

// Constraints (sim/constraints.h): [[constraint]], [[rope]] and [constraints].
enum class ConstraintType : std::uint8_t { Rod, Pivot, Wire };
inline constexpr int kConstraintTypes = 3;

enum class ConstraintMethod : std::uint8_t { Lagrange, Projection };

struct ConstraintDef {
  ConstraintType type = ConstraintType::Rod;
  std::size_t a = 0, b = 0;               // particles; b: rods only
  std::array<double, 3> point{0, 0, 0};   // pivot: the fixed point; wire: the circle's centre
  std::array<double, 3> normal{0, 0, 1};  // wire: unit normal of the circle's plane
  double length = 1.0;                    // rod, pivot: the distance; wire: the radius (> 0)
};

struct ConstraintParams {
  ConstraintMethod method = ConstraintMethod::Lagrange;
  double ks = 100.0;         // lagrange feedback: C̈ = ... − ks C (1/s²)
  double kd = 20.0;          // lagrange feedback: ... − kd Ċ (1/s); 2√ks is critical
  double tolerance = 1e-10;  // lagrange: CG relative residual; projection: |C| and |Ċ| left, m, m/s
  int maxIterations = 1000;  // CG iterations per solve, or projection sweeps per pass
  // lagrange: the direct linear-time solve where the constraints form a forest (no loop of
  // rods; sim/constraint_tree.h), CG elsewhere; false: CG always.
  bool direct = true;
};

}  // namespace partsim
