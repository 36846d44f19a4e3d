// scene_parser.cpp — TOML (toml++) -> SceneSpec, validating every value as it is read
// (table_reader.h). Each table has its read*() function; [[force]], [[collider]] and
// [[field]] types are read by their registry entries (scene_types.h).
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <sstream>

#include "core/byte_size.h"
#include "core/error.h"
#include "scene/constraint_reader.h"
#include "scene/draw_reader.h"
#include "scene/overlay_reader.h"
#include "scene/scene_spec.h"
#include "scene/scene_types.h"
#include "scene/table_reader.h"
#include "scene/toml.h"
#include "scene/toml_guard.h"
#include "sim/cloth.h"
#include "solvers/integrator.h"

namespace partsim {
namespace {

bool isIntegrator(const std::string& name) {
  const auto& names = integratorNames();
  return std::find(names.begin(), names.end(), name) != names.end();
}

void readCompare(TableReader& r, SceneSpec& s) {
  const toml::node* n = r.node("integrators");
  if (!n) r.failTable("missing required key 'integrators' (e.g. [\"euler\", \"rk4\", \"verlet\"])");
  const toml::array* a = n->as_array();
  if (!a || a->empty() || a->size() > 8)
    r.fail(n->source(), "integrators", "expected 1 to 8 integrator names, got " + describe(*n));
  for (const auto& e : *a) {
    if (!e.is_string()) r.fail(e.source(), "integrators", "expected a name, got " + describe(e));
    const std::string name = e.as_string()->get();
    if (!isIntegrator(name))
      r.fail(e.source(), "integrators", expectedOneOf(integratorNames(), name));
    s.compareIntegrators.push_back(name);
  }
  if (s.render.motionBlur > 1)
    r.failTable("[render] motion_blur needs a single world: it is not supported with [compare]");
  s.compareOffset = r.vec3("offset", s.compareOffset, "a shift [x, y, z] in metres between copies");
}

const std::vector<std::string> kTopLevel = {
    "compare",    "scene",      "solver",      "camera",   "render",  "video", "particle",
    "particles",  "spring",     "force",       "collider", "emitter", "field", "cloth",
    "collisions", "constraint", "constraints", "rope",     "overlay"};

// The table (or array of tables) named `key`, with its kind checked.
const toml::table* subTable(TableReader& top, const std::string& key) {
  const toml::node* n = top.node(key);
  if (!n) return nullptr;
  if (!n->is_table())
    top.fail(n->source(), key, "expected a table [" + key + "], got " + describe(*n));
  return n->as_table();
}
std::vector<const toml::table*> tableArray(TableReader& top, const std::string& key) {
  std::vector<const toml::table*> out;
  const toml::node* n = top.node(key);
  if (!n) return out;
  const toml::array* a = n->as_array();
  if (!a || !a->is_array_of_tables())
    top.fail(n->source(), key, "expected an array of tables [[" + key + "]], got " + describe(*n));
  for (const auto& e : *a) out.push_back(e.as_table());
  return out;
}

void readScene(TableReader& r, SceneSpec& s) {
  const toml::node* nameNode = r.node("name");
  if (!nameNode) r.failTable("missing required key 'name'");
  if (!nameNode->is_string())
    r.fail(nameNode->source(), "name", "expected a string, got " + describe(*nameNode));
  s.name = nameNode->as_string()->get();
  const bool ok =
      !s.name.empty() && s.name != "." && s.name != ".." && s.name.size() <= 100 &&
      std::all_of(s.name.begin(), s.name.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.';
      });
  if (!ok)
    r.fail(nameNode->source(), "name",
           "expected a plain name of at most 100 letters, digits, '-', '_' or '.' (it names "
           "the output folder and must not leave it), got " +
               quoteForMessage(s.name));
  s.duration = r.real("duration", s.duration, 0.0, 1e6, "a duration in seconds, > 0", true);
  s.fps = static_cast<int>(r.integer("fps", s.fps, 1, 1000, "frames per second, 1 to 1000"));
  s.seed = static_cast<std::uint64_t>(
      r.integer("seed", 1, 0, std::numeric_limits<long long>::max(), "a non-negative integer"));
  if (const long long frames = frameCountFor(s.duration, s.fps); frames > SceneLimits::kMaxFrames)
    r.failTable("duration × fps gives " + std::to_string(frames) +
                " frames (round(duration × fps) + 1), more than " +
                std::to_string(SceneLimits::kMaxFrames) + " frames");
  s.preroll = r.real("preroll", s.preroll, 0.0, 1e6, "a time in seconds, >= 0", false);
  if (const long long frames = std::llround(s.preroll * s.fps); frames > SceneLimits::kMaxFrames)
    r.failTable("preroll × fps gives " + std::to_string(frames) + " frames, more than " +
                std::to_string(SceneLimits::kMaxFrames) + " frames");
}

void readSolver(TableReader& r, SceneSpec& s) {
  s.integrator = r.string("integrator", s.integrator, integratorNames());
  s.dt = r.real("dt", s.dt, 0.0, 10.0, "a time step in seconds, > 0 and <= 10", true);
  s.tolerance = r.real("tolerance", s.tolerance, 0.0, 1.0, "a tolerance in (0, 1]", true);
  s.cgTolerance =
      r.real("cg_tolerance", s.cgTolerance, 0.0, 1.0, "a relative residual in (0, 1]", true);
  s.cgMaxIterations = static_cast<int>(r.integer("cg_max_iterations", s.cgMaxIterations, 1, 1000000,
                                                 "an iteration cap, 1 to 1000000"));
  s.cgPreconditioner = r.string("cg_preconditioner", s.cgPreconditioner, cgPreconditionerNames());
  s.cgWarmStart = r.boolean("cg_warm_start", s.cgWarmStart);
  s.maxSpeed = r.real("max_speed", s.maxSpeed, 0.0, 1e12, "a speed in m/s, > 0", true);
  s.restSpeed = r.real("rest_speed", s.restSpeed, 0.0, 1e6, "a speed in m/s, > 0", true);
}

// [camera]: eye and target within ±kMaxCameraCoordinate, then the renderer's own test of the
// view in float (core/view.h cameraProblem), so check and render agree on every camera.
// The shortest text that reads back as d ("1.5", "0.1").
std::string shortest(double d) {
  char buf[32];
  const auto end = std::to_chars(buf, buf + sizeof buf, d).ptr;
  return std::string(buf, end);
}

// [[camera.key]]: t (increasing), eye and target (required), fov (default: [camera] fov).
void readCameraKeys(TableReader& camera, SceneSpec& s) {
  const toml::node* n = camera.node("key");
  if (!n) return;
  const toml::array* a = n->as_array();
  if (!a || !a->is_array_of_tables())
    camera.fail(n->source(), "key",
                "expected an array of tables [[camera.key]], got " + describe(*n));
  auto f3 = [](std::array<double, 3> d) {
    return Vec3f{static_cast<float>(d[0]), static_cast<float>(d[1]), static_cast<float>(d[2])};
  };
  for (const auto& e : *a) {
    TableReader r(*e.as_table(), camera.file(), "[[camera.key]]");
    for (const char* key : {"t", "eye", "target"})
      if (!r.has(key)) r.failTable(std::string("missing required key '") + key + "'");
    CameraKey k;
    const toml::node* tNode = r.table().get("t");
    k.t = r.real("t", 0.0, 0.0, 1e6, "a time in seconds, 0 to 1e6");
    if (!s.camera.keys.empty() && !(k.t > s.camera.keys.back().t))
      r.fail(tNode->source(), "t",
             "expected a time after the previous key's t = " + shortest(s.camera.keys.back().t));
    k.eye = f3(r.vec3("eye", {}, "an array of 3 numbers"));
    k.target = f3(r.vec3("target", {}, "an array of 3 numbers"));
    k.fovDeg = static_cast<float>(r.real("fov", s.camera.fovDeg, 1.0, 179.0,
                                         "a vertical field of view in degrees, 1 to 179"));
    CameraSpec at = s.camera;
    at.eye = k.eye;
    at.target = k.target;
    if (const CameraProblem p = cameraProblem(at); p != CameraProblem::kNone)
      r.failTable(cameraProblemText(p));
    r.finish();
    s.camera.keys.push_back(k);
  }
}

void readCamera(TableReader& r, SceneSpec& s) {
  auto f3 = [](std::array<double, 3> d) {
    return Vec3f{static_cast<float>(d[0]), static_cast<float>(d[1]), static_cast<float>(d[2])};
  };
  auto d3 = [](Vec3f f) { return std::array<double, 3>{f[0], f[1], f[2]}; };
  for (const char* key : {"eye", "target"}) {
    const toml::node* n = r.table().get(key);
    if (!n) continue;
    for (double v : r.vec3(*n, key, "an array of 3 numbers"))
      if (!(std::abs(v) <= kMaxCameraCoordinate)) {
        std::ostringstream m;
        m << "expected coordinates within ±1e15 m, got " << v;
        r.fail(n->source(), key, m.str());
      }
  }
  const auto eye = r.vec3("eye", d3(s.camera.eye));
  const auto target = r.vec3("target", d3(s.camera.target));
  const auto up = r.direction("up", d3(s.camera.up));
  s.camera.fovDeg = static_cast<float>(
      r.real("fov", s.camera.fovDeg, 1.0, 179.0, "a vertical field of view in degrees, 1 to 179"));
  s.camera.eye = f3(eye);
  s.camera.target = f3(target);
  s.camera.up = f3(up);
  if (const CameraProblem p = cameraProblem(s.camera); p != CameraProblem::kNone)
    r.failTable(cameraProblemText(p));
  s.camera.orbitDegPerSec = static_cast<float>(r.real(
      "orbit_speed", 0.0, -3600.0, 3600.0, "an angular speed in degrees per second, |w| <= 3600"));
  s.camera.follow = static_cast<int>(
      r.integer("follow", -1, 0, SceneLimits::kMaxParticles, "a [[particle]] index, 0-based"));
  readCameraKeys(r, s);
}

void readRender(TableReader& r, SceneSpec& s) {
  RenderSpec& rs = s.render;
  const char* side = "a size in pixels, 2 to 8192";
  rs.width = static_cast<int>(r.integer("width", rs.width, 2, SceneLimits::kMaxImageSide, side));
  rs.height = static_cast<int>(r.integer("height", rs.height, 2, SceneLimits::kMaxImageSide, side));
  rs.background = r.color("background", rs.background);
  rs.msaa = static_cast<int>(r.integer("msaa", rs.msaa, 1, 4, "samples per pixel, 1 to 4"));
  rs.ground = r.boolean("ground", rs.ground);
  rs.groundHeight =
      static_cast<float>(r.real("ground_height", rs.groundHeight, -1e6, 1e6, "a height in metres"));
  rs.groundExtent = static_cast<float>(
      r.real("ground_size", rs.groundExtent, 0.0, 1e5, "a half-size in metres, > 0", true));
  rs.groundTile = static_cast<float>(
      r.real("ground_tile", rs.groundTile, 0.0, 1e5, "a tile size in metres, > 0", true));
  const auto gc = r.colorList("ground_colors");
  if (!gc.empty()) {
    if (gc.size() != 2) r.failTable("ground_colors: expected two colours [[r,g,b], [r,g,b]]");
    rs.groundColorA = gc[0];
    rs.groundColorB = gc[1];
  }
  rs.shadows = r.boolean("shadows", rs.shadows);
  rs.dropShadows = r.boolean("drop_shadows", rs.dropShadows);
  rs.dropLines = r.boolean("drop_lines", rs.dropLines);
  rs.dropLineMinHeight = static_cast<float>(
      r.real("drop_line_min_height", rs.dropLineMinHeight, 0.0, 1e5, "a height in metres, >= 0"));
  rs.minSplat = r.boolean("min_splat", rs.minSplat);
  rs.motionBlur = static_cast<int>(r.integer("motion_blur", rs.motionBlur, 1, kMaxMotionBlur,
                                             "a number of sub-frames, 1 (none) to 16"));
  s.trails =
      static_cast<int>(r.integer("trails", 0, 0, 1000, "a trail length in frames, 0 to 1000"));
  s.trailWidth = static_cast<float>(
      r.real("trail_width", s.trailWidth, 0.0, 64.0, "a width in pixels (at 720 rows), > 0", true));
  readModelDraw(r, s);
  const auto l = r.direction("light_dir", {rs.lightDir[0], rs.lightDir[1], rs.lightDir[2]});
  rs.lightDir = {static_cast<float>(l[0]), static_cast<float>(l[1]), static_cast<float>(l[2])};
}

void readVideo(TableReader& r, SceneSpec& s) {
  s.video.crf = static_cast<int>(r.integer("crf", s.video.crf, 0, 51, "an x264 CRF, 0 to 51"));
  s.video.preset = r.string("preset", s.video.preset, kX264Presets);
  if (const toml::node* n = r.node("max_size")) {
    const auto* text = n->as_string();
    const auto bytes = text ? parseByteSize(text->get()) : std::nullopt;
    if (!bytes)
      r.fail(n->source(), "max_size",
             "expected a size such as \"5MB\" (units B, kB, MB, GB; decimal), got " + describe(*n));
    s.video.maxBytes = *bytes;
  }
  s.video.chroma444 = r.string("chroma", "420", {"420", "444"}) == "444";
}

constexpr double kMaxMass = 1e12;

void readParticle(TableReader& r, SceneSpec& s) {
  ParticleInit p;
  const auto x = r.vec3("position", {0, 0, 0});
  const auto v = r.vec3("velocity", {0, 0, 0});
  std::copy(x.begin(), x.end(), p.x);
  std::copy(v.begin(), v.end(), p.v);
  p.mass = r.real("mass", 1.0, 0.0, kMaxMass, "a mass in kg, > 0", true);
  p.radius = static_cast<float>(r.real("radius", 0.02, 0.0, 1e4, "a radius in metres, > 0", true));
  const auto c = r.color("color", {1.0f, 0.6f, 0.2f});
  std::copy(c.begin(), c.end(), p.color);
  p.pinned = r.boolean("pinned", false);
  readEntityTrail(r, s, s.particles.size(), 1, false);
  s.particles.push_back(p);
}

void readColoring(TableReader& r, ColoringSpec& c, const std::vector<std::string>& modes) {
  c.by = r.string("color_by", "none", modes);
  c.colors = r.colorList("colors");
  if (const toml::node* n = r.node("speed_range")) {
    const toml::array* a = n->as_array();
    if (!a || a->size() != 2)
      r.fail(n->source(), "speed_range", "expected [min, max] in m/s, got " + describe(*n));
    c.speedLo = r.number(*a->get(0), "speed_range", "[min, max] in m/s");
    c.speedHi = r.number(*a->get(1), "speed_range", "[min, max] in m/s");
    if (!(c.speedHi > c.speedLo)) r.fail(n->source(), "speed_range", "expected max > min");
  }
  if (c.by != "none" && c.colors.empty())
    c.colors = {{0.2f, 0.5f, 1.0f}, {0.6f, 0.9f, 1.0f}, {1.0f, 1.0f, 1.0f}};
}

// A key of another shape is an error naming the shape (not "unknown key").
void rejectKeys(TableReader& r, const BlockSpec& b, std::initializer_list<const char*> keys) {
  for (const char* key : keys)
    if (const toml::node* n = r.node(key))
      r.fail(n->source(), key, "does not apply to shape = \"" + b.shape + "\"");
}

// shape = "box": min, max; "sphere": center, outer_radius, inner_radius; "disc", "ring": also
// normal and thickness.
void readBlockShape(TableReader& r, BlockSpec& b) {
  b.shape = r.string("shape", b.shape, {"box", "sphere", "disc", "ring"});
  if (b.shape == "box") {
    rejectKeys(r, b, {"center", "outer_radius", "inner_radius", "normal", "thickness"});
    b.min = r.vec3("min", b.min);
    b.max = r.vec3("max", b.max);
    for (int k = 0; k < 3; ++k)
      if (b.min[k] > b.max[k]) r.failTable("'min' must not exceed 'max' in any coordinate");
    return;
  }
  rejectKeys(r, b, {"min", "max"});
  if (b.shape == "sphere") rejectKeys(r, b, {"normal", "thickness"});
  b.center = r.vec3("center", b.center);
  b.outerRadius = r.real("outer_radius", b.outerRadius, 0.0, 1e6, "a radius in metres, > 0", true);
  const double innerDefault = b.shape == "ring" ? b.outerRadius : 0.0;
  b.innerRadius = r.real("inner_radius", innerDefault, 0.0, 1e6, "a radius in metres, >= 0");
  if (b.innerRadius > b.outerRadius) r.failTable("'inner_radius' must not exceed 'outer_radius'");
  if (b.shape == "sphere") return;
  b.normal = r.direction("normal", b.normal);
  b.thickness = r.real("thickness", b.thickness, 0.0, 1e6, "a thickness in metres, >= 0");
}

void readBlock(TableReader& r, SceneSpec& s) {
  BlockSpec b;
  b.count =
      r.integer("count", -1, 0, SceneLimits::kMaxParticles, "a particle count, 0 to 20000000");
  if (b.count < 0) r.failTable("missing required key 'count'");
  readBlockShape(r, b);
  b.angularVelocity = r.vec3("angular_velocity", b.angularVelocity, "[wx, wy, wz] in rad/s");
  b.velocity = r.vec3("velocity", b.velocity);
  b.velocityJitter = r.real("velocity_jitter", 0.0, 0.0, 1e6, "a speed in m/s, >= 0");
  b.mass = r.real("mass", b.mass, 0.0, kMaxMass, "a mass in kg, > 0", true);
  b.radius =
      static_cast<float>(r.real("radius", b.radius, 0.0, 1e4, "a radius in metres, > 0", true));
  b.color = r.color("color", b.color);
  readColoring(r, b.coloring, {"none", "speed", "id"});
  s.blocks.push_back(b);
}

void readSpring(TableReader& r, SceneSpec& s, std::size_t particleCount) {
  SpringSpec sp;
  const std::string range =
      "an index of a [[particle]], 0 to " + std::to_string(particleCount) + " - 1";
  for (const char* key : {"a", "b"}) {
    const toml::node* n = r.node(key);
    if (!n) r.failTable(std::string("missing required key '") + key + "'");
    if (!n->is_integer() || n->as_integer()->get() < 0 ||
        static_cast<std::size_t>(n->as_integer()->get()) >= particleCount)
      r.fail(n->source(), key, "expected " + range + ", got " + describe(*n));
    (key[0] == 'a' ? sp.a : sp.b) = static_cast<std::size_t>(n->as_integer()->get());
  }
  if (sp.a == sp.b) r.failTable("a spring needs two different particles ('a' equals 'b')");
  sp.ks = r.real("ks", sp.ks, 0.0, 1e12, "a stiffness in N/m, >= 0");
  sp.kd = r.real("kd", sp.kd, 0.0, 1e12, "a damping in N·s/m, >= 0");
  sp.rest = r.real("rest", -1.0, 0.0, 1e6, "a rest length in metres, >= 0");
  sp.show = r.boolean("show", sp.show);
  s.springs.push_back(sp);
}

// The `type` of a [[force]], [[collider]] or [[field]] table (one of `types`), then the
// keys its registry entry reads.
template <class Spec, class Target>
void readTyped(TableReader& r, const std::vector<SceneType<Spec, Target>>& types, Spec& spec) {
  const std::vector<std::string> names = typeNames(types);
  if (!r.has("type")) r.failTable("missing required key 'type' (" + joinNames(names) + ")");
  spec.type = r.string("type", "", names);
  findType(types, spec.type)->parse(r, spec);
}

void readForce(TableReader& r, SceneSpec& s) {
  ForceSpec f;
  readTyped(r, forceTypes(), f);
  s.forces.push_back(f);
}

void readField(TableReader& r, SceneSpec& s) {
  FieldSpec g;
  readTyped(r, fieldTypes(), g);
  s.fields.push_back(g);
}

// Integrators that work on a generic first-order state (what a flow scene is).
const std::vector<std::string>& flowIntegrators() { return firstOrderIntegratorNames(); }
bool worksOnFlow(const std::string& integrator) {
  const auto& ok = flowIntegrators();
  return std::find(ok.begin(), ok.end(), integrator) != ok.end();
}
std::string flowIntegratorMessage(const std::string& integrator) {
  return "\"" + integrator +
         "\" needs the x/v split of a second-order (force) system, but a scene with "
         "velocity fields ([[field]]) is the first-order system dx/dt = g(x, t); use one of " +
         joinNames(flowIntegrators());
}
// "euler, midpoint, rk4 or dopri5"
std::string flowIntegratorList() {
  const auto& names = flowIntegrators();
  std::string list = names.front();
  for (std::size_t i = 1; i < names.size(); ++i)
    list += (i + 1 < names.size() ? ", " : " or ") + names[i];
  return list;
}

// A flow scene (any [[field]]) is first order: no forces, no springs, a generic integrator.
void checkFlowScene(const toml::table& root, const std::string& path, SceneSpec& s) {
  if (s.fields.empty()) return;
  const auto firstTable = [&](const char* key) -> const toml::table* {
    const toml::array* a = root.get(key) ? root.get(key)->as_array() : nullptr;
    return a && !a->empty() ? a->get(0)->as_table() : nullptr;
  };
  const toml::table* field = firstTable("field");
  const std::string fieldAt =
      field ? " (the first [[field]] is at line " + std::to_string(field->source().begin.line) + ")"
            : std::string();
  if (s.collisions.particles) {
    const toml::table& t = *root.get("collisions")->as_table();
    TableReader(t, path, "[collisions]")
        .fail(t.get("particles")->source(), "particles",
              "a scene with velocity fields" + fieldAt +
                  " cannot have particle contacts: dx/dt = g(x, t) sets every velocity, so "
                  "contact impulses would have no effect; remove the key or the [[field]] tables");
  }
  for (const char* key : {"force", "spring", "cloth", "constraint", "rope"})
    if (const toml::table* t = firstTable(key))
      TableReader(*t, path, std::string("[[") + key + "]]")
          .failTable(std::string("a scene with velocity fields") + fieldAt +
                     " cannot have forces or springs: dx/dt = g(x, t) sets the velocity "
                     "directly, so they would have no effect; remove the [[" +
                     key + "]] tables or the [[field]] tables");
  const toml::node* solver = root.get("solver");
  const toml::node* integ =
      solver && solver->as_table() ? solver->as_table()->get("integrator") : nullptr;
  if (!integ) {
    s.integrator = "rk4";  // the default for flow scenes (symplectic-euler needs x/v)
    return;
  }
  if (!worksOnFlow(s.integrator))
    TableReader(*solver->as_table(), path, "[solver]")
        .fail(integ->source(), "integrator", flowIntegratorMessage(s.integrator));
}

ContactParams readContact(TableReader& r, ContactParams c) {
  c.restitution = r.real("restitution", c.restitution, 0.0, 1.0, "a restitution in [0, 1]");
  c.friction = r.real("friction", c.friction, 0.0, 1.0, "a friction in [0, 1]");
  return c;
}

// [collisions]: particles as solid spheres (sim/particle_contacts.h).
void readCollisions(TableReader& r, SceneSpec& s) {
  CollisionsSpec& c = s.collisions;
  c.particles = r.boolean("particles", c.particles);
  ParticleContactParams& p = c.params;
  p.restitution = r.real("restitution", p.restitution, 0.0, 1.0, "a restitution in [0, 1]");
  p.friction = r.real("friction", p.friction, 0.0, 1.0, "a friction coefficient in [0, 1]");
  p.iterations = static_cast<int>(
      r.integer("iterations", p.iterations, 1, 1000, "sweeps per step, 1 to 1000"));
}

void readCollider(TableReader& r, SceneSpec& s) {
  ColliderSpec c;
  readTyped(r, colliderTypes(), c);
  c.contact = readContact(r, c.contact);
  s.colliders.push_back(c);
}

// A cloth error at `key` (or at the table when the key is absent: its default is at fault).
[[noreturn]] void failClothKey(TableReader& r, const char* key, const std::string& msg) {
  if (const toml::node* n = r.table().get(key)) r.fail(n->source(), key, msg);
  r.failTable(std::string(key) + ": " + msg);
}

// [[cloth]] origin, u, v: the grid's corner and edges (non-zero, not parallel).
void readClothGeometry(TableReader& r, ClothParams& p) {
  p.origin = r.vec3("origin", p.origin, "a corner [x, y, z] in metres");
  p.u = r.vec3("u", p.u, "an edge vector [x, y, z] in metres");
  p.v = r.vec3("v", p.v, "an edge vector [x, y, z] in metres");
  const auto len = [](const Vec3d& a) {
    return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  };
  if (len(p.u) < 1e-9)
    failClothKey(r, "u", "expected a non-zero edge vector, got a zero-length vector");
  if (len(p.v) < 1e-9)
    failClothKey(r, "v", "expected a non-zero edge vector, got a zero-length vector");
  const Vec3d cross{p.u[1] * p.v[2] - p.u[2] * p.v[1], p.u[2] * p.v[0] - p.u[0] * p.v[2],
                    p.u[0] * p.v[1] - p.u[1] * p.v[0]};
  if (len(cross) < 1e-6 * len(p.u) * len(p.v))
    failClothKey(r, r.has("v") ? "v" : "u", "expected u and v not parallel (they span the cloth)");
}

// [[cloth]] resolution = [nu, nv].
void readClothResolution(TableReader& r, ClothParams& p) {
  const toml::node* n = r.node("resolution");
  if (!n) return;
  const char* expected = "[nu, nv], particles along u and v, each an integer 2 to 512";
  const toml::array* a = n->as_array();
  if (!a || a->size() != 2)
    r.fail(n->source(), "resolution",
           std::string("expected ") + expected + ", got " + describe(*n));
  int* side[2] = {&p.nu, &p.nv};
  for (std::size_t k = 0; k < 2; ++k) {
    const toml::node& e = *a->get(k);
    if (!e.is_integer() || e.as_integer()->get() < 2 || e.as_integer()->get() > 512)
      r.fail(e.source(), "resolution",
             std::string("expected ") + expected + ", got " + describe(e));
    *side[k] = static_cast<int>(e.as_integer()->get());
  }
}

// [[cloth]] mass, radius and the stiffness and damping of the three spring kinds.
void readClothMaterial(TableReader& r, ClothParams& p) {
  p.mass = r.real("mass", p.mass, 0.0, kMaxMass, "a total mass in kg, > 0", true);
  p.radius =
      static_cast<float>(r.real("radius", p.radius, 0.0, 1e4, "a radius in metres, > 0", true));
  const char* stiff = "a stiffness in N/m (per spring), >= 0";
  const char* damp = "a damping in N·s/m (per spring), >= 0";
  p.structural.ks = r.real("ks_structural", p.structural.ks, 0.0, 1e12, stiff);
  p.structural.kd = r.real("kd_structural", p.structural.kd, 0.0, 1e12, damp);
  p.shear.ks = r.real("ks_shear", p.shear.ks, 0.0, 1e12, stiff);
  p.shear.kd = r.real("kd_shear", p.shear.kd, 0.0, 1e12, damp);
  p.bend.ks = r.real("ks_bend", p.bend.ks, 0.0, 1e12, stiff);
  p.bend.kd = r.real("kd_bend", p.bend.kd, 0.0, 1e12, damp);
}

// [[cloth]] pins: named sets (clothPinSetNames()) and grid coordinates [i, j], sorted and
// without repeats.
void readClothPins(TableReader& r, ClothParams& p) {
  const toml::node* n = r.node("pins");
  if (!n) return;
  const auto& names = clothPinSetNames();
  const std::string expected = "a list of pin sets (" + joinNames(names) +
                               ") and/or grid coordinates [i, j] with 0 <= i < " +
                               std::to_string(p.nu) + " and 0 <= j < " + std::to_string(p.nv);
  const toml::array* a = n->as_array();
  if (!a) r.fail(n->source(), "pins", "expected " + expected + ", got " + describe(*n));
  for (const auto& e : *a) {
    if (e.is_string()) {
      const std::string name = e.as_string()->get();
      if (!clothPinSet(name, p.nu, p.nv, p.pins))
        r.fail(e.source(), "pins", expectedOneOf(names, name, " or [i, j]"));
      continue;
    }
    const toml::array* ij = e.as_array();
    const int hi[2] = {p.nu, p.nv};
    GridCoord g{};
    bool ok = ij && ij->size() == 2;
    for (std::size_t k = 0; ok && k < 2; ++k) {
      const toml::node& c2 = *ij->get(k);
      ok = c2.is_integer() && c2.as_integer()->get() >= 0 && c2.as_integer()->get() < hi[k];
      if (ok) g[k] = static_cast<int>(c2.as_integer()->get());
    }
    if (!ok) r.fail(e.source(), "pins", "expected " + expected + ", got " + describe(e));
    p.pins.push_back(g);
  }
  std::sort(p.pins.begin(), p.pins.end());
  p.pins.erase(std::unique(p.pins.begin(), p.pins.end()), p.pins.end());
}

// [[cloth]] self_collision and thickness (default: twice the radius; only with self_collision).
void readClothSelfCollision(TableReader& r, ClothParams& p) {
  p.selfCollision = r.boolean("self_collision", false);
  p.thickness = r.real("thickness", 2.0 * static_cast<double>(p.radius), 0.0, 1e4,
                       "a thickness in metres, > 0", true);
  if (r.has("thickness") && !p.selfCollision)
    failClothKey(r, "thickness", "only used with self_collision = true (add it, or remove this)");
}

// [[cloth]]: a rectangular grid of particles and springs (sim/cloth.h). `clothParticles`
// counts the particles of all [[cloth]] tables so far (SceneLimits::kMaxClothParticles).
void readCloth(TableReader& r, SceneSpec& s, long long& clothParticles) {
  ClothSpec c;
  ClothParams& p = c.params;
  readClothGeometry(r, p);
  readClothResolution(r, p);
  clothParticles += static_cast<long long>(p.nu) * p.nv;
  if (clothParticles > SceneLimits::kMaxClothParticles)
    failClothKey(r, "resolution",
                 "the [[cloth]] tables hold " + std::to_string(clothParticles) +
                     " particles together, more than the limit of " +
                     std::to_string(SceneLimits::kMaxClothParticles));
  readClothMaterial(r, p);
  readClothPins(r, p);
  c.frontColor = r.color("front_color", c.frontColor);
  c.backColor = r.color("back_color", c.backColor);
  p.color = c.frontColor;
  c.showParticles = r.boolean("show_particles", c.showParticles);
  readClothSelfCollision(r, p);
  s.cloths.push_back(c);
}

void readEmitter(TableReader& r, SceneSpec& s) {
  EmitterSpec e;
  EmitterParams& p = e.params;
  const std::string shape = r.string("shape", "point", {"point", "disc", "box"});
  p.shape = shape == "point"  ? EmitterShape::Point
            : shape == "disc" ? EmitterShape::Disc
                              : EmitterShape::Box;
  p.position = r.vec3("position", p.position);
  p.discRadius = r.real("disc_radius", p.discRadius, 0.0, 1e6, "a radius in metres, > 0", true);
  const auto box = r.vec3("box_size", {0.2, 0.2, 0.2}, "box edge lengths [x, y, z] in metres");
  for (int k = 0; k < 3; ++k) p.boxHalf[k] = 0.5 * std::abs(box[k]);
  p.rate = r.real("rate", p.rate, 0.0, 1e8, "particles per second, >= 0");
  p.direction = r.direction("direction", p.direction);
  p.spreadDeg = r.real("spread", p.spreadDeg, 0.0, 180.0, "a cone half-angle in degrees, 0 to 180");
  p.speed = r.real("speed", p.speed, 0.0, 1e6, "a speed in m/s, >= 0");
  p.speedJitter = r.real("speed_jitter", 0.0, 0.0, 1e6, "a speed in m/s, >= 0");
  p.lifetime = r.real("lifetime", p.lifetime, 0.0, 1e6, "a lifetime in seconds, > 0", true);
  p.lifetimeJitter = r.real("lifetime_jitter", 0.0, 0.0, 1e6, "seconds, >= 0");
  p.mass = r.real("mass", p.mass, 0.0, kMaxMass, "a mass in kg, > 0", true);
  p.size = static_cast<float>(r.real("radius", p.size, 0.0, 1e4, "a radius in metres, > 0", true));
  p.sizeJitter = static_cast<float>(r.real("radius_jitter", 0.0, 0.0, 1e4, "metres, >= 0"));
  p.color = r.color("color", p.color);
  p.start = r.real("start", 0.0, 0.0, 1e6, "a time in seconds, >= 0");
  p.stop = r.real("stop", 1e6, 0.0, 1e6, "a time in seconds, >= 0");
  if (p.stop < p.start) r.failTable("'stop' is before 'start'");
  readColoring(r, e.coloring, {"none", "age", "speed", "id"});
  s.emitters.push_back(e);
}

// The parsed TOML document; a syntax error is an InputError naming file:line:column. The
// guard (toml_guard.h) sees the text first: toml++ 3.3.0 crashes on some of what it refuses.
toml::table parseToml(const std::string& text, const std::string& path) {
  guardTomlText(text, path);
  try {
    return toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    std::ostringstream s;
    s << path << ":" << e.source().begin.line << ":" << e.source().begin.column
      << ": TOML syntax error: " << e.description();
    throw InputError(s.str());
  } catch (const TomlCheckFailed& e) {
    throw InputError(path + ": the TOML parser failed on this file (" + e.what() +
                     "); it is not valid TOML");
  }
}

// [camera] follow names a [[particle]] entry (read after the camera, so checked here).
void checkFollowed(TableReader& top, const std::string& path, const SceneSpec& s) {
  if (s.camera.follow < 0 || static_cast<std::size_t>(s.camera.follow) < s.particles.size()) return;
  const toml::table& camera = *top.table().get("camera")->as_table();
  TableReader(camera, path, "[camera]")
      .fail(camera.get("follow")->source(), "follow",
            "expected the index of a [[particle]] entry, 0 to " +
                std::to_string(static_cast<long long>(s.particles.size()) - 1) + ", got " +
                std::to_string(s.camera.follow) +
                (s.particles.empty() ? " (the scene has no [[particle]] entries)" : ""));
}

// Every table of the file, each with its read*() function and then checked for unknown keys.
void readTables(TableReader& top, const std::string& path, SceneSpec& s) {
  const toml::table* scene = subTable(top, "scene");
  if (!scene)
    throw InputError(path + ":1:1: missing the required table [scene] (with name = \"...\")");
  auto each = [&](const toml::table* t, const char* where, auto&& fn) {
    if (!t) return;
    TableReader r(*t, path, where);
    fn(r);
    r.finish();
  };
  each(scene, "[scene]", [&](TableReader& r) { readScene(r, s); });
  each(subTable(top, "solver"), "[solver]", [&](TableReader& r) { readSolver(r, s); });
  each(subTable(top, "camera"), "[camera]", [&](TableReader& r) { readCamera(r, s); });
  each(subTable(top, "render"), "[render]", [&](TableReader& r) { readRender(r, s); });
  each(subTable(top, "video"), "[video]", [&](TableReader& r) { readVideo(r, s); });
  each(subTable(top, "compare"), "[compare]", [&](TableReader& r) { readCompare(r, s); });
  each(subTable(top, "overlay"), "[overlay]", [&](TableReader& r) { readOverlay(r, s); });
  for (const auto* t : tableArray(top, "particle"))
    each(t, "[[particle]]", [&](TableReader& r) { readParticle(r, s); });
  for (const auto* t : tableArray(top, "particles"))
    each(t, "[[particles]]", [&](TableReader& r) { readBlock(r, s); });
  for (const auto* t : tableArray(top, "spring"))
    each(t, "[[spring]]", [&](TableReader& r) { readSpring(r, s, s.particles.size()); });
  const std::size_t declared = s.particles.size();  // [[constraint]] indices refer to these
  for (const auto* t : tableArray(top, "constraint"))
    each(t, "[[constraint]]", [&](TableReader& r) { readConstraint(r, s, declared); });
  each(subTable(top, "constraints"), "[constraints]",
       [&](TableReader& r) { readConstraintSettings(r, s); });
  for (const auto* t : tableArray(top, "rope"))
    each(t, "[[rope]]", [&](TableReader& r) { readRope(r, s); });
  for (const auto* t : tableArray(top, "force"))
    each(t, "[[force]]", [&](TableReader& r) { readForce(r, s); });
  for (const auto* t : tableArray(top, "collider"))
    each(t, "[[collider]]", [&](TableReader& r) { readCollider(r, s); });
  for (const auto* t : tableArray(top, "emitter"))
    each(t, "[[emitter]]", [&](TableReader& r) { readEmitter(r, s); });
  long long clothParticles = 0;
  for (const auto* t : tableArray(top, "cloth"))
    each(t, "[[cloth]]", [&](TableReader& r) { readCloth(r, s, clothParticles); });
  for (const auto* t : tableArray(top, "field"))
    each(t, "[[field]]", [&](TableReader& r) { readField(r, s); });
  each(subTable(top, "collisions"), "[collisions]", [&](TableReader& r) { readCollisions(r, s); });
  checkFollowed(top, path, s);
}

// [compare] lanes of a flow scene need integrators that work on a first-order state.
void checkCompareOnFlow(const toml::table& root, const std::string& path, const SceneSpec& s) {
  if (s.fields.empty()) return;
  for (const auto& name : s.compareIntegrators)
    if (!worksOnFlow(name))
      TableReader(*root.get("compare")->as_table(), path, "[compare]")
          .failTable("integrator \"" + name +
                     "\" needs the x/v split and cannot integrate a velocity-field scene (use " +
                     flowIntegratorList() + ")");
}

// Unknown top-level tables, with a suggestion.
void checkTopLevel(const toml::table& root, const TableReader& top) {
  for (const auto& [k, v] : root) {
    const std::string key(k.str());
    if (std::find(kTopLevel.begin(), kTopLevel.end(), key) != kTopLevel.end()) continue;
    const std::string near = nearest(key, kTopLevel);
    top.fail(
        k.source(), keyForMessage(key),
        "unknown table or key" + (near.empty() ? std::string() : "; did you mean '" + near + "'?"));
  }
}

// The particle limit counts every [compare] lane: each is a copy of the scene. Empty: within.
std::string particleLimitProblem(const SceneSpec& s) {
  const long long each = s.maxParticleEstimate();  // <= 1e18, so 8 lanes do not overflow
  const auto lanes = static_cast<long long>(std::max<std::size_t>(1, s.compareIntegrators.size()));
  if (each * lanes <= SceneLimits::kMaxParticles) return {};
  const std::string limit = "more than the limit of " + std::to_string(SceneLimits::kMaxParticles) +
                            " (check [[particles]] count and [[emitter]] rate × lifetime)";
  if (lanes == 1)
    return "the scene would hold up to " + std::to_string(each) + " particles at once, " + limit;
  return "the scene's " + std::to_string(lanes) + " [compare] lanes would hold up to " +
         std::to_string(each) + " particles each, " + std::to_string(each * lanes) + " together, " +
         limit;
}

void checkParticleLimit(const SceneSpec& s, const std::string& path) {
  if (const std::string problem = particleLimitProblem(s); !problem.empty())
    throw InputError(path + ":1:1: " + problem);
}

}  // namespace

long long frameCountFor(double duration, int fps) { return std::llround(duration * fps) + 1; }

int SceneSpec::frameCount() const { return static_cast<int>(frameCountFor(duration, fps)); }

int SceneSpec::prerollFrames() const { return static_cast<int>(std::llround(preroll * fps)); }

// With no preroll exactly k / fps, the time every frame had before the key existed.
double SceneSpec::frameTime(int k) const { return static_cast<double>(k + prerollFrames()) / fps; }

long long SceneSpec::maxParticleEstimate() const {
  double n = static_cast<double>(particles.size());
  for (const auto& b : blocks) n += static_cast<double>(b.count);
  for (const auto& c : cloths) n += static_cast<double>(c.params.nu) * c.params.nv;
  for (const auto& e : emitters) {
    const double window = std::min(e.params.stop, duration) - e.params.start;
    const double life = e.params.lifetime + e.params.lifetimeJitter;
    n += e.params.rate * std::max(0.0, std::min(window, life)) + 1.0;
  }
  return static_cast<long long>(std::min(n, 1e18));
}

SceneSpec parseSceneText(const std::string& text, const std::string& path) {
  const toml::table root = parseToml(text, path);
  SceneSpec s;
  s.path = path;
  TableReader top(root, path, "scene file:");
  readTables(top, path, s);
  checkFlowScene(root, path, s);
  checkCompareOnFlow(root, path, s);
  checkConstraintIntegrators(root, path, s);
  checkModelDraw(root, path, s);
  checkTopLevel(root, top);
  checkParticleLimit(s, path);
  return s;
}

SceneSpec parseScene(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open the scene file (" + std::strerror(errno) + ")");
  // Not past the limit (a huge file, /dev/zero): the guard refuses it with the rest unread.
  std::string text;
  std::vector<char> chunk(std::size_t{1} << 16);
  while (in && text.size() <= TomlLimits::kMaxFileBytes) {
    in.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
    text.append(chunk.data(), static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) throw InputError(path + ": cannot read the scene file");
  return parseSceneText(text, path);
}

void validateOverrides(const SceneSpec& s) {
  auto bad = [](const std::string& m) { throw InputError(m); };
  if (!(s.dt > 0.0 && s.dt <= 10.0 && std::isfinite(s.dt)))
    bad("--dt: expected a time step in seconds, > 0 and <= 10");
  if (!(s.duration > 0.0 && s.duration <= 1e6 && std::isfinite(s.duration)))
    bad("--duration: expected a duration in seconds, > 0");
  if (s.fps < 1 || s.fps > 1000) bad("--fps: expected frames per second, 1 to 1000");
  if (const long long frames = frameCountFor(s.duration, s.fps); frames > SceneLimits::kMaxFrames)
    bad("--duration/--fps: " + std::to_string(frames) + " frames, more than " +
        std::to_string(SceneLimits::kMaxFrames) + " frames");
  if (s.render.width < 2 || s.render.height < 2 || s.render.width > SceneLimits::kMaxImageSide ||
      s.render.height > SceneLimits::kMaxImageSide)
    bad("--size: expected WxH with each side 2 to 8192");
  if (!isIntegrator(s.integrator))
    bad("--integrator: unknown integrator \"" + s.integrator + "\" (" +
        joinNames(integratorNames()) + ")");
  if (!s.fields.empty() && !worksOnFlow(s.integrator))
    bad("--integrator: " + flowIntegratorMessage(s.integrator));
  if (const std::string problem = particleLimitProblem(s); !problem.empty()) bad(problem);
  if (const std::string problem = constraintIntegratorProblem(s, s.integrator); !problem.empty())
    bad("--integrator: " + problem);
}

}  // namespace partsim
