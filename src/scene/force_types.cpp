// force_types.cpp — the [[force]] types (scene_types.h): keys, validation, and the force
// object each builds (sim/forces/). Documented in docs/scene-format.md, [[force]].
#include <algorithm>
#include <cmath>
#include <memory>

#include "scene/scene_types.h"
#include "scene/table_reader.h"
#include "sim/forces/attraction.h"
#include "sim/forces/fields.h"
#include "sim/forces/unary.h"
#include "sim/particle_system.h"

namespace partsim {
namespace {

void parseGravity(TableReader& r, ForceSpec& f) { f.g = r.vec3("g", f.g); }
void buildGravity(const ForceSpec& f, ForceTarget& t) {
  t.particles.addForce(std::make_unique<Gravity>(f.g));
  t.gravity = std::max(t.gravity, std::sqrt(f.g[0] * f.g[0] + f.g[1] * f.g[1] + f.g[2] * f.g[2]));
}

void parseDrag(TableReader& r, ForceSpec& f) {
  f.k = r.real("k", 0.1, 0.0, 1e9, "a drag coefficient in N·s/m, >= 0");
}
void buildDrag(const ForceSpec& f, ForceTarget& t) {
  t.particles.addForce(std::make_unique<ViscousDrag>(f.k));
}

void parseAttraction(TableReader& r, ForceSpec& f) {
  f.k = r.real("k", 1.0, 0.0, 1e30, "a strength, >= 0");
  f.softening = r.real("softening", 0.0, 0.0, 1e6, "a length in metres, >= 0");
}
void buildAttraction(const ForceSpec& f, ForceTarget& t) {
  t.particles.addForce(std::make_unique<Attraction>(f.k, f.softening));
}

void parseVortex(TableReader& r, ForceSpec& f) {
  f.center = r.vec3("center", f.center);
  f.axis = r.direction("axis", f.axis);
  f.strength = r.real("strength", 1.0, -1e12, 1e12, "a swirl strength in m²/s², |s| <= 1e12");
  f.core = r.real("core", 0.1, 0.0, 1e6, "a core radius in metres, > 0", true);
  f.pull = r.real("pull", 0.0, 0.0, 1e12, "an inward acceleration in m/s², >= 0");
}
void buildVortex(const ForceSpec& f, ForceTarget& t) {
  t.particles.addForce(std::make_unique<Vortex>(f.center, f.axis, f.strength, f.core, f.pull));
}

// sink and source: PointAttraction with k = +strength and -strength.
void parseSinkOrSource(TableReader& r, ForceSpec& f) {
  f.center = r.vec3("center", f.center);
  f.strength = r.real("strength", 1.0, 0.0, 1e30, "a strength in m³/s², >= 0");
  f.softening = r.real("softening", 0.1, 0.0, 1e6, "a length in metres, >= 0");
}
void buildSink(const ForceSpec& f, ForceTarget& t) {
  t.particles.addForce(
      std::make_unique<PointAttraction>(f.type, f.center, f.strength, f.softening));
}
void buildSource(const ForceSpec& f, ForceTarget& t) {
  t.particles.addForce(
      std::make_unique<PointAttraction>(f.type, f.center, -f.strength, f.softening));
}

void parsePointAttraction(TableReader& r, ForceSpec& f) {
  f.center = r.vec3("center", f.center);
  f.k = r.real("k", 1.0, 0.0, 1e30, "a strength in m³/s², >= 0");
  f.softening = r.real("softening", 0.0, 0.0, 1e6, "a length in metres, >= 0");
}
void buildPointAttraction(const ForceSpec& f, ForceTarget& t) {
  t.particles.addForce(std::make_unique<PointAttraction>(f.type, f.center, f.k, f.softening));
}

void parseWind(TableReader& r, ForceSpec& f) {
  f.velocity = r.vec3("velocity", f.velocity, "a wind velocity [x, y, z] in m/s");
  f.k = r.real("k", 0.1, 0.0, 1e9, "a drag coefficient in N·s/m, >= 0");
  f.turbulence = r.real("turbulence", 0.0, 0.0, 1e6, "a gust speed in m/s, >= 0");
  f.scale = r.real("scale", 1.0, 0.0, 1e6, "a gust length in metres, > 0", true);
}
void buildWind(const ForceSpec& f, ForceTarget& t) {
  t.particles.addForce(
      std::make_unique<Wind>(f.velocity, f.k, f.turbulence, f.scale, t.seed, t.stream));
}

}  // namespace

const std::vector<ForceType>& forceTypes() {
  static const std::vector<ForceType> types = {
      {"gravity", {"g"}, parseGravity, buildGravity},
      {"drag", {"k"}, parseDrag, buildDrag},
      {"attraction", {"k", "softening"}, parseAttraction, buildAttraction},
      {"vortex", {"center", "axis", "strength", "core", "pull"}, parseVortex, buildVortex},
      {"sink", {"center", "strength", "softening"}, parseSinkOrSource, buildSink},
      {"source", {"center", "strength", "softening"}, parseSinkOrSource, buildSource},
      {"wind", {"velocity", "k", "turbulence", "scale"}, parseWind, buildWind},
      {"point-attraction",
       {"center", "k", "softening"},
       parsePointAttraction,
       buildPointAttraction},
  };
  return types;
}

}  // namespace partsim
