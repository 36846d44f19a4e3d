// constraint_reader.cpp — [[constraint]], [[rope]] and [constraints] (constraint_reader.h):
// every value validated as it is read (table_reader.h), errors at file:line:column.
#include "scene/constraint_reader.h"

#include <algorithm>
#include <cmath>

#include "scene/draw_reader.h"
#include "scene/table_reader.h"

namespace partsim {
namespace {

double distance(const double* p, const double* q) {
  return std::hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]);
}

// `key`, an index of one of the first `count` [[particle]] entries, not pinned.
std::size_t readIndex(TableReader& r, const char* key, const SceneSpec& s, std::size_t count) {
  const toml::node* n = r.node(key);
  if (!n) r.failTable(std::string("missing required key '") + key + "'");
  if (!n->is_integer() || n->as_integer()->get() < 0 ||
      static_cast<std::size_t>(n->as_integer()->get()) >= count)
    r.fail(n->source(), key,
           "expected an index of a [[particle]], 0 to " + std::to_string(count) + " - 1, got " +
               describe(*n));
  const auto i = static_cast<std::size_t>(n->as_integer()->get());
  if (s.particles[i].pinned)
    r.fail(n->source(), key,
           "particle " + std::to_string(i) +
               " is pinned: a constraint on it would have nothing to move (use a \"pivot\" "
               "with `point` at its position to hang a particle from a fixed point)");
  return i;
}

// `key` (a length or radius in metres, > 0) or, when absent, `initial` (which must be > 0).
double readLength(TableReader& r, const char* key, double initial) {
  if (r.has(key)) return r.real(key, 0.0, 0.0, 1e6, "a length in metres, > 0", true);
  r.node(key);  // known, absent
  if (!(initial > 1e-12))
    r.failTable(std::string("the particles start at distance 0, so the default '") + key +
                "' (the initial distance) would be 0; give a length > 0");
  return initial;
}

void noteFirst(SceneSpec& s, const TableReader& r) {
  if (s.constraints.firstLine == 0)
    s.constraints.firstLine = static_cast<int>(r.table().source().begin.line);
}

}  // namespace

void readConstraint(TableReader& r, SceneSpec& s, std::size_t particleCount) {
  static const std::vector<std::string> kTypes = {"rod", "pivot", "wire"};
  if (!r.has("type")) r.failTable("missing required key 'type' (" + joinNames(kTypes) + ")");
  const std::string type = r.string("type", "", kTypes);
  ConstraintDef c;
  c.a = readIndex(r, "a", s, particleCount);
  const double* xa = s.particles[c.a].x;
  if (type == "rod") {
    c.type = ConstraintType::Rod;
    c.b = readIndex(r, "b", s, particleCount);
    if (c.a == c.b) r.failTable("a rod needs two different particles ('a' equals 'b')");
    c.length = readLength(r, "length", distance(xa, s.particles[c.b].x));
  } else if (type == "pivot") {
    c.type = ConstraintType::Pivot;
    c.point = r.vec3("point", c.point, "a fixed point [x, y, z] in metres");
    c.length = readLength(r, "length", distance(xa, c.point.data()));
  } else {
    c.type = ConstraintType::Wire;
    for (const ConstraintDef& d : s.constraints.defs)
      if (d.type == ConstraintType::Wire && d.a == c.a)
        r.fail(r.table().get("a")->source(), "a",
               "particle " + std::to_string(c.a) +
                   " is already on a wire: a bead can be on one wire only (two circles meet "
                   "in at most two points)");
    c.point = r.vec3("center", c.point, "the circle's centre [x, y, z] in metres");
    c.normal = r.direction("normal", c.normal);
    c.length = readLength(r, "radius", distance(xa, c.point.data()));
  }
  noteFirst(s, r);
  s.constraints.defs.push_back(c);
}

void readConstraintSettings(TableReader& r, SceneSpec& s) {
  ConstraintParams& p = s.constraints.params;
  const std::string method = r.string("method", "lagrange", {"lagrange", "projection"});
  p.method = method == "lagrange" ? ConstraintMethod::Lagrange : ConstraintMethod::Projection;
  p.ks = r.real("ks", p.ks, 0.0, 1e12, "a feedback stiffness in 1/s², >= 0");
  p.kd = r.real("kd", p.kd, 0.0, 1e12, "a feedback damping in 1/s, >= 0");
  p.tolerance = r.real("tolerance", p.tolerance, 0.0, 1.0, "a tolerance in (0, 1]", true);
  s.constraints.show = r.boolean("show", s.constraints.show);
  p.direct = r.string("solver", "auto", {"auto", "cg"}) == "auto";
  p.maxIterations = static_cast<int>(
      r.integer("max_iterations", p.maxIterations, 1, 1000000, "an iteration cap, 1 to 1000000"));
}

void readRope(TableReader& r, SceneSpec& s) {
  const auto start = r.vec3("start", {0.0, 2.0, 0.0}, "an end point [x, y, z] in metres");
  const auto end = r.vec3("end", {1.0, 2.0, 0.0}, "an end point [x, y, z] in metres");
  const auto count =
      static_cast<std::size_t>(r.integer("count", 10, 2, 100000, "a particle count, 2 to 100000"));
  if (!(distance(start.data(), end.data()) > 1e-9))
    r.failTable("'start' and 'end' are the same point: the rope would have length 0");
  ParticleInit p;
  p.mass = r.real("mass", 0.05, 0.0, 1e12, "a mass in kg (per particle), > 0", true);
  const double endMass = r.real("end_mass", p.mass, 0.0, 1e12, "a mass in kg, > 0", true);
  p.radius = static_cast<float>(r.real("radius", 0.02, 0.0, 1e4, "a radius in metres, > 0", true));
  const auto color = r.color("color", {0.9f, 0.75f, 0.3f});
  std::copy(color.begin(), color.end(), p.color);
  const std::string link = r.string("link", "rod", {"rod", "spring"});
  const double ks = r.real("ks", 1000.0, 0.0, 1e12, "a stiffness in N/m, >= 0");
  const double kd = r.real("kd", 1.0, 0.0, 1e12, "a damping in N·s/m, >= 0");
  const bool pinStart = r.boolean("pin_start", false);
  const bool pinEnd = r.boolean("pin_end", false);
  if (pinStart && pinEnd && count == 2 && link == "rod")
    r.failTable("a rope of 2 particles pinned at both ends has nothing left to move");
  const std::size_t first = s.particles.size();
  readEntityTrail(r, s, first, count, true);
  for (std::size_t k = 0; k < count; ++k) {
    const double t = static_cast<double>(k) / static_cast<double>(count - 1);
    for (int c = 0; c < 3; ++c)
      p.x[c] =
          start[static_cast<std::size_t>(c)] * (1.0 - t) + end[static_cast<std::size_t>(c)] * t;
    p.pinned = (k == 0 && pinStart) || (k + 1 == count && pinEnd);
    if (k + 1 == count) p.mass = endMass;
    s.particles.push_back(p);
  }
  if (link == "spring") {
    for (std::size_t k = first; k + 1 < first + count; ++k)
      s.springs.push_back(SpringSpec{k, k + 1, ks, kd, -1.0});
    return;
  }
  // Rods; a link to a pinned end is a pivot about that end (a rod needs two moving particles).
  noteFirst(s, r);
  for (std::size_t k = first; k + 1 < first + count; ++k) {
    ConstraintDef c;
    const ParticleInit& pa = s.particles[k];
    const ParticleInit& pb = s.particles[k + 1];
    c.length = distance(pa.x, pb.x);
    if (pa.pinned || pb.pinned) {
      c.type = ConstraintType::Pivot;
      c.a = pa.pinned ? k + 1 : k;
      const double* anchor = pa.pinned ? pa.x : pb.x;
      std::copy(anchor, anchor + 3, c.point.begin());
    } else {
      c.type = ConstraintType::Rod;
      c.a = k;
      c.b = k + 1;
    }
    s.constraints.defs.push_back(c);
  }
}

std::string constraintIntegratorProblem(const SceneSpec& s, const std::string& name) {
  if (s.constraints.defs.empty() || s.constraints.params.method != ConstraintMethod::Lagrange ||
      name != "implicit-euler")
    return {};
  return "integrator \"implicit-euler\" cannot keep lagrange constraints (the first "
         "[[constraint]] or [[rope]] of rods is at line " +
         std::to_string(s.constraints.firstLine) +
         "): the multipliers are computed in every derivEval, which the implicit step does not "
         "call; use an explicit integrator, or [constraints] method = \"projection\"";
}

void checkConstraintIntegrators(const toml::table& root, const std::string& path,
                                const SceneSpec& s) {
  if (const std::string problem = constraintIntegratorProblem(s, s.integrator); !problem.empty()) {
    const toml::table& solver = *root.get("solver")->as_table();  // the default is explicit
    TableReader(solver, path, "[solver]")
        .fail(solver.get("integrator")->source(), "integrator", problem);
  }
  for (const auto& name : s.compareIntegrators)
    if (const std::string problem = constraintIntegratorProblem(s, name); !problem.empty())
      TableReader(*root.get("compare")->as_table(), path, "[compare]").failTable(problem);
}

}  // namespace partsim
