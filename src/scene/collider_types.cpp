// collider_types.cpp — the [[collider]] types (scene_types.h): keys, validation, and the
// collider each builds (sim/collider.h). The contact keys (restitution, friction) are read
// for every type by the parser. Documented in docs/scene-format.md, [[collider]].
#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>

#include "scene/scene_types.h"
#include "scene/table_reader.h"
#include "sim/box_collider.h"
#include "sim/world.h"

namespace partsim {
namespace {

// The drawing keys every shown type reads after `show`: colour, and for flat faces opacity.
void parseLook(TableReader& r, ColliderSpec& c, double defaultOpacity) {
  c.color = r.color("color", c.color);
  c.opacity = r.real("opacity", defaultOpacity, 0.0, 1.0, "an opacity in [0, 1]");
}

// [[collider]] size = [w, h] of a plane's drawn patch: two numbers > 0.
std::array<double, 2> readPatchSize(TableReader& r, std::array<double, 2> def) {
  const toml::node* n = r.node("size");
  if (!n) return def;
  const char* expected = "a patch size [width, height] in metres, each > 0";
  const toml::array* a = n->as_array();
  if (!a || a->size() != 2)
    r.fail(n->source(), "size", std::string("expected ") + expected + ", got " + describe(*n));
  std::array<double, 2> v{};
  for (std::size_t k = 0; k < 2; ++k) {
    v[k] = r.number(*a->get(k), "size", expected);
    if (!(v[k] > 0.0 && v[k] <= 1e6))
      r.fail(a->get(k)->source(), "size",
             std::string("expected ") + expected + ", got " + describe(*a->get(k)));
  }
  return v;
}

void parsePlane(TableReader& r, ColliderSpec& c) {
  c.point = r.vec3("point", c.point);
  c.normal = r.direction("normal", c.normal);
  c.show = r.boolean("show", false);
  c.size = readPatchSize(r, c.size);
  parseLook(r, c, 1.0);
}
void buildPlane(const ColliderSpec& c, World& w) {
  w.colliders.push_back(std::make_unique<PlaneCollider>(c.point, c.normal, c.contact));
  if (!c.show) return;
  // The patch's height runs up the plane's steepest direction (world y projected onto it), its
  // width across; a horizontal plane's width runs along x.
  const Vec3d& n = c.normal;
  const auto along = [&](Vec3d a) {  // a projected onto the plane, normalised
    const double an = a[0] * n[0] + a[1] * n[1] + a[2] * n[2];
    for (int k = 0; k < 3; ++k) a[k] -= an * n[k];
    const double len = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    for (double& x : a) x /= len;
    return a;
  };
  const auto cross = [](const Vec3d& a, const Vec3d& b) {
    return Vec3d{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  };
  Vec3d u, v;
  if (std::abs(n[1]) < 0.999) {
    v = along({0, 1, 0});
    u = cross(v, n);
  } else {
    u = along({1, 0, 0});
    v = cross(n, u);
  }
  PlaneDraw d;
  for (int k = 0; k < 3; ++k) {
    d.center[k] = static_cast<float>(c.point[k]);
    d.u[k] = static_cast<float>(0.5 * c.size[0] * u[k]);
    d.v[k] = static_cast<float>(0.5 * c.size[1] * v[k]);
  }
  d.color = c.color;
  d.opacity = static_cast<float>(c.opacity);
  w.shownPlanes.push_back(d);
}

void parseSphere(TableReader& r, ColliderSpec& c) {
  c.center = r.vec3("center", c.center);
  c.radius = r.real("radius", 1.0, 0.0, 1e6, "a radius in metres, > 0", true);
  c.show = r.boolean("show", false);
  c.drawRadius = r.real("draw_radius", c.radius, 0.0, 1e6, "a drawn radius in metres, > 0", true);
  c.color = r.color("color", c.color);
}
void buildSphere(const ColliderSpec& c, World& w) {
  w.colliders.push_back(std::make_unique<SphereCollider>(c.center, c.radius, c.contact));
  if (!c.show) return;
  SphereDraw d;
  for (int k = 0; k < 3; ++k) d.center[k] = static_cast<float>(c.center[k]);
  d.radius = static_cast<float>(c.drawRadius > 0.0 ? c.drawRadius : c.radius);
  d.color = c.color;
  w.shownSpheres.push_back(d);
}

void parseBox(TableReader& r, ColliderSpec& c) {
  c.boxMin = r.vec3("min", c.boxMin, "a corner [x, y, z] in metres");
  c.boxMax = r.vec3("max", c.boxMax, "a corner [x, y, z] in metres");
  for (int k = 0; k < 3; ++k) {
    if (c.boxMin[k] < c.boxMax[k]) continue;
    std::ostringstream msg;
    msg << "expected max > min on every axis, but on "
        << "xyz"[k] << " min is " << c.boxMin[k] << " and max is " << c.boxMax[k];
    const char* key = r.has("max") ? "max" : "min";  // the key given (or the table: defaults)
    if (const toml::node* at = r.table().get(key)) r.fail(at->source(), key, msg.str());
    r.failTable(msg.str());
  }
  c.inside = r.boolean("inside", c.inside);
  c.show = r.boolean("show", false);
  parseLook(r, c, c.inside ? 0.15 : 1.0);
  c.drawMargin = r.real("draw_margin", 0.0, 0.0, 1e6, "a margin in metres, >= 0");
  const double smallest =
      std::min({c.boxMax[0] - c.boxMin[0], c.boxMax[1] - c.boxMin[1], c.boxMax[2] - c.boxMin[2]});
  if (!c.inside && !(2.0 * c.drawMargin < smallest)) {
    std::ostringstream msg;
    msg << "expected less than half the solid box's smallest edge (" << smallest << " m), got "
        << c.drawMargin;
    r.fail(r.table().get("draw_margin")->source(), "draw_margin", msg.str());
  }
}
void buildBox(const ColliderSpec& c, World& w) {
  w.colliders.push_back(std::make_unique<BoxCollider>(c.boxMin, c.boxMax, c.inside, c.contact));
  if (!c.show) return;
  // The drawn box lies draw_margin beyond the collision surface, on its illegal side: a point
  // particle of that radius touches the drawn faces.
  const double grow = c.inside ? c.drawMargin : -c.drawMargin;
  BoxDraw d;
  for (int k = 0; k < 3; ++k) {
    d.min[k] = static_cast<float>(c.boxMin[k] - grow);
    d.max[k] = static_cast<float>(c.boxMax[k] + grow);
  }
  d.color = c.color;
  d.opacity = static_cast<float>(c.opacity);
  w.shownBoxes.push_back(d);
}

}  // namespace

const std::vector<ColliderType>& colliderTypes() {
  static const std::vector<ColliderType> types = {
      {"plane", {"point", "normal", "show", "size", "color", "opacity"}, parsePlane, buildPlane},
      {"sphere", {"center", "radius", "show", "draw_radius", "color"}, parseSphere, buildSphere},
      {"box",
       {"min", "max", "inside", "show", "color", "opacity", "draw_margin"},
       parseBox,
       buildBox},
  };
  return types;
}

}  // namespace partsim
