// collider_types.cpp — the [[collider]] types (scene_types.h): keys, validation, and the
// collider each builds (sim/collider.h). The contact keys (restitution, friction) are read
// for every type by the parser. Documented in docs/scene-format.md, [[collider]].
#include <memory>
#include <sstream>

#include "scene/scene_types.h"
#include "scene/table_reader.h"
#include "sim/box_collider.h"
#include "sim/world.h"

namespace partsim {
namespace {

void parsePlane(TableReader& r, ColliderSpec& c) {
  c.point = r.vec3("point", c.point);
  c.normal = r.direction("normal", c.normal);
}
void buildPlane(const ColliderSpec& c, World& w) {
  w.colliders.push_back(std::make_unique<PlaneCollider>(c.point, c.normal, c.contact));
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
}
void buildBox(const ColliderSpec& c, World& w) {
  w.colliders.push_back(std::make_unique<BoxCollider>(c.boxMin, c.boxMax, c.inside, c.contact));
}

}  // namespace

const std::vector<ColliderType>& colliderTypes() {
  static const std::vector<ColliderType> types = {
      {"plane", {"point", "normal"}, parsePlane, buildPlane},
      {"sphere", {"center", "radius", "show", "draw_radius", "color"}, parseSphere, buildSphere},
      {"box", {"min", "max", "inside"}, parseBox, buildBox},
  };
  return types;
}

}  // namespace partsim
