// scene_spec.h — a scene as validated, typed data (what the TOML file says, nothing
// built yet). parseScene() makes one from a file, buildWorld() turns one into a World.
// Every value has passed validation; the keys and units are documented in docs/scene-format.md.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/view.h"
#include "scene/overlay_spec.h"
#include "sim/model_draw.h"
#include "sim/params.h"

namespace partsim {

using Vec3d = std::array<double, 3>;

struct ColoringSpec {       // color_by, colors, speed_range of [[emitter]] and [[particles]]
  std::string by = "none";  // none | age | speed | id
  std::vector<std::array<float, 3>> colors;  // the ramp, young/slow/low id -> old/fast
  double speedLo = 0.0, speedHi = 10.0;
};

struct BlockSpec {  // [[particles]]
  long long count = 0;
  std::string shape = "box";           // box | sphere | disc | ring
  Vec3d min{-1, 0, -1}, max{1, 2, 1};  // box: corners
  Vec3d center{0, 1, 0};               // sphere, disc, ring
  double outerRadius = 1.0;            // sphere, disc, ring: m
  double innerRadius = 0.0;            // sphere, disc: default 0; ring: default outerRadius
  Vec3d normal{0, 1, 0};               // disc, ring: the plane's normal (unit)
  double thickness = 0.0;              // disc, ring: spread along the normal, m
  Vec3d angularVelocity{0, 0, 0};      // rad/s, a rigid rotation about rotationCenter()
  Vec3d rotationCenter() const {       // box: its centre; the others: center
    if (shape != "box") return center;
    return {(min[0] + max[0]) / 2, (min[1] + max[1]) / 2, (min[2] + max[2]) / 2};
  }
  Vec3d velocity{0, 0, 0};
  double velocityJitter = 0.0;
  double mass = 0.01;
  float radius = 0.01f;
  std::array<float, 3> color{0.3f, 0.6f, 1.0f};
  ColoringSpec coloring;  // by speed or id (age: block particles live forever)
};

struct SpringSpec {  // [[spring]]
  std::size_t a = 0, b = 0;
  double ks = 100.0, kd = 0.5;
  double rest = -1.0;  // < 0: the initial distance
  bool show = true;    // drawn when [render] springs = "lines"
};

// [render] springs, arrows and trail_particles (scene/draw_reader.cpp, sim/model_draw.h):
// the model drawn. Off by default: nothing of it is built.
struct ModelDrawSpec {
  bool springs = false;  // springs = "lines"
  SpringLineParams springLines;
  bool arrows = false;  // arrows = "velocity" or "force"
  ArrowParams arrowParams;
  std::vector<std::size_t> trailParticles;  // sorted, no repeats; empty: every particle
};

// [[force]], [[field]], [[collider]]: `type` names a registry entry (scene_types.h), which
// reads the parameters below that it uses; the others keep their defaults.
struct ForceSpec {   // [[force]]
  std::string type;  // a forceTypes() name
  Vec3d g{0, -9.81, 0};
  double k = 0.0;
  double softening = 0.0;
  // force fields (sim/forces/fields.h)
  Vec3d center{0, 0, 0};    // vortex, sink, source, point-attraction
  Vec3d axis{0, 1, 0};      // vortex (unit)
  Vec3d velocity{0, 0, 0};  // wind: mean air velocity
  double strength = 1.0;    // vortex (m²/s²), sink/source (m³/s²)
  double core = 0.1;        // vortex core radius
  double pull = 0.0;        // vortex inward pull (m/s²)
  double turbulence = 0.0;  // wind: RMS gust speed (m/s)
  double scale = 1.0;       // wind: gust length scale (m)
};

struct FieldSpec {   // [[field]]: a velocity field, ẋ = g(x, t) (sim/velocity_field.h)
  std::string type;  // a fieldTypes() name
  Vec3d center{0, 0, 0}, axis{0, 1, 0};  // rotation (axis unit)
  double omega = 1.0;                    // rotation: rad/s; double-gyre: ω (rad/s)
  Vec3d origin{0, 0, 0};                 // double-gyre: corner of the domain
  Vec3d xAxis{1, 0, 0}, yAxis{0, 1, 0};  // double-gyre: orthonormal in-plane axes
  double size = 1.0;                     // double-gyre: domain height (m); width 2·size
  double amplitude = 0.1, epsilon = 0.25;
  Vec3d velocity{0, 0, 0};  // uniform
};

struct ColliderSpec {  // [[collider]]
  std::string type;    // a colliderTypes() name
  Vec3d point{0, 0, 0}, normal{0, 1, 0};
  Vec3d center{0, 0, 0};
  double radius = 1.0;
  Vec3d boxMin{-1, 0, -1}, boxMax{1, 2, 1};  // box: corners, min < max on every axis
  bool inside = true;                        // box: a container (else a solid block)
  ContactParams contact;
  bool show = false;                              // draw it (a SphereDraw, BoxDraw, PlaneDraw)
  double drawRadius = -1;                         // sphere: drawn radius, m; < 0: `radius`
  std::array<float, 3> color{0.7f, 0.7f, 0.72f};  // drawn colour
  double opacity = 1.0;                           // box, plane: drawn opacity, 0..1
  double drawMargin = 0.0;                        // box: drawn this far beyond its surface, m
  std::array<double, 2> size{4.0, 4.0};           // plane: the drawn patch's width and height, m
};

struct ClothSpec {     // [[cloth]] (sim/cloth.h)
  ClothParams params;  // grid, mass, springs, pins (resolved to grid coordinates)
  std::array<float, 3> frontColor{0.8f, 0.2f, 0.2f}, backColor{0.6f, 0.15f, 0.15f};
  bool showParticles = false;  // also draw the particles as spheres
};

struct EmitterSpec {  // [[emitter]]
  EmitterParams params;
  ColoringSpec coloring;
};

struct CollisionsSpec {    // [collisions] (sim/particle_contacts.h)
  bool particles = false;  // every particle a solid sphere of its radius
  ParticleContactParams params;
};

// [[constraint]], [[rope]] and [constraints] (sim/constraints.h). Ropes are expanded by the
// parser: their particles are appended to `particles` after the [[particle]] entries, their
// links to `defs` (rods) or `springs`.
struct ConstraintsSpec {
  ConstraintParams params;
  std::vector<ConstraintDef> defs;  // lengths resolved (a default is the initial distance)
  int firstLine = 0;                // the first [[constraint]] or rod [[rope]] (for messages)
  bool show = true;                 // draw them as lines
};

// x264's presets, fastest first: [video] preset and the --preset flags.
inline const std::vector<std::string> kX264Presets = {
    "ultrafast", "superfast", "veryfast", "faster", "fast", "medium", "slow", "slower", "veryslow"};

struct VideoSpec {  // [video]
  int crf = 20;
  std::string preset = "veryfast";
  std::uint64_t maxBytes = 0;  // max_size: the MP4 at most this many bytes (0: no limit)
  bool chroma444 = false;      // chroma = "444": yuv444p (full-resolution colour) for small frames
};

struct SceneSpec {
  std::string path;  // the file it came from
  // [scene]
  std::string name;
  double duration = 10.0;
  int fps = 30;
  std::uint64_t seed = 1;
  double preroll = 0.0;  // seconds simulated before frame 0, rounded to whole frames
  // [solver]
  std::string integrator = "symplectic-euler";
  double dt = 1e-3;
  double tolerance = 1e-6;
  double cgTolerance = 1e-10;  // implicit-euler: CG relative residual (IntegratorOptions)
  int cgMaxIterations = 200;   // implicit-euler: CG iteration cap
  std::string cgPreconditioner = "hybrid";  // implicit-euler: a cgPreconditionerNames() name
  bool cgWarmStart = true;                  // implicit-euler: CG from the last step's Δv
  double maxSpeed = 1e4;
  double restSpeed = -1.0;  // < 0: derived from gravity and the step
  // [camera], [render], [video]
  CameraSpec camera;
  RenderSpec render;
  // [compare]: one copy of the scene per integrator, drawn side by side (lane k shifted by
  // (k - (n-1)/2)·compareOffset); empty = a single world with `integrator`.
  std::vector<std::string> compareIntegrators;
  Vec3d compareOffset{2.5, 0.0, 0.0};
  int trails = 0;           // [render] trails: frames of history per particle, 0 = none
  float trailWidth = 2.0f;  // [render] trail_width, pixels at 720 rows
  ModelDrawSpec draw;       // [render] springs, arrows, trail_particles
  VideoSpec video;
  // [overlay] with the command-line flags applied (scene/overlay_spec.h); the flags as given,
  // for the frame cache's manifest
  OverlaySpec overlay;
  OverlayFlags overlayFlags;
  // effects
  std::vector<ParticleInit> particles;
  std::vector<BlockSpec> blocks;
  std::vector<SpringSpec> springs;
  std::vector<ForceSpec> forces;
  std::vector<FieldSpec> fields;  // non-empty: a flow scene (first-order, no forces)
  std::vector<ColliderSpec> colliders;
  std::vector<EmitterSpec> emitters;
  std::vector<ClothSpec> cloths;
  CollisionsSpec collisions;
  ConstraintsSpec constraints;

  int frameCount() const;                 // frameCountFor(duration, fps)
  int prerollFrames() const;              // round(preroll × fps): frames simulated, not shown
  double frameTime(int k) const;          // simulated time of frame k: (k + prerollFrames()) / fps
  long long maxParticleEstimate() const;  // explicit + blocks + cloth + emitters' rate × lifetime
};

// Limits that protect the machine from a typo (a 10⁹-particle block, a 10⁶-pixel frame).
struct SceneLimits {
  static constexpr long long kMaxParticles = 20'000'000;
  static constexpr long long kMaxClothParticles = 1'048'576;  // all [[cloth]] together
  static constexpr int kMaxImageSide = 8192;
  static constexpr long long kMaxFrames = 1'000'000;
};

// The frames of `duration` seconds at `fps`: round(duration × fps) + 1 (frame 0 is t = 0, or
// t = frameTime(0) after a preroll).
long long frameCountFor(double duration, int fps);

// Reads and validates a scene file. Throws InputError "file:line:column: key: message".
SceneSpec parseScene(const std::string& path);
// Same, from text (the path is used in messages only).
SceneSpec parseSceneText(const std::string& text, const std::string& path);

// Why integrator `name` cannot run the scene's constraints (lagrange under implicit-euler), or
// "" when it can.
std::string constraintIntegratorProblem(const SceneSpec& spec, const std::string& name);

// Re-checks what command-line overrides can change; throws InputError naming `origin`.
void validateOverrides(const SceneSpec& spec);

}  // namespace partsim
