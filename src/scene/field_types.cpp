// field_types.cpp — the [[field]] types (scene_types.h): keys, validation, and the velocity
// field each builds (sim/velocity_field.h). Documented in docs/scene-format.md, [[field]].
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include "scene/scene_types.h"
#include "scene/table_reader.h"
#include "sim/flow_system.h"
#include "sim/velocity_field.h"

namespace partsim {
namespace {

constexpr double kPi = 3.14159265358979323846;

void parseRotation(TableReader& r, FieldSpec& g) {
  g.center = r.vec3("center", g.center);
  g.axis = r.direction("axis", g.axis);
  g.omega = r.real("omega", 1.0, -1e6, 1e6, "an angular velocity in rad/s, |ω| <= 1e6");
}
void buildRotation(const FieldSpec& g, FlowSystem& flow) {
  flow.addField(std::make_unique<RotationField>(g.center, g.axis, g.omega));
}

// x_axis and y_axis must be perpendicular; y_axis is then made exactly orthonormal to x_axis.
void orthonormalizeGyreAxes(TableReader& r, FieldSpec& g) {
  const double dot = g.xAxis[0] * g.yAxis[0] + g.xAxis[1] * g.yAxis[1] + g.xAxis[2] * g.yAxis[2];
  if (std::abs(dot) > 1e-6) {
    const char* key = r.has("y_axis") ? "y_axis" : "x_axis";  // defaults are perpendicular
    r.fail(r.table().get(key)->source(), key,
           "expected x_axis and y_axis to be perpendicular, got directions at " +
               std::to_string(std::acos(std::clamp(dot, -1.0, 1.0)) * 180.0 / kPi) + " degrees");
  }
  for (int k = 0; k < 3; ++k) g.yAxis[k] -= dot * g.xAxis[k];
  const double len =
      std::sqrt(g.yAxis[0] * g.yAxis[0] + g.yAxis[1] * g.yAxis[1] + g.yAxis[2] * g.yAxis[2]);
  for (double& c : g.yAxis) c /= len;
}

void parseDoubleGyre(TableReader& r, FieldSpec& g) {
  g.origin = r.vec3("origin", g.origin);
  g.size = r.real("size", 1.0, 0.0, 1e6, "a length in metres, > 0", true);
  g.xAxis = r.direction("x_axis", g.xAxis);
  g.yAxis = r.direction("y_axis", g.yAxis);
  orthonormalizeGyreAxes(r, g);
  g.amplitude = r.real("amplitude", 0.1, -1e6, 1e6, "an amplitude A in sizes per second");
  g.epsilon = r.real("epsilon", 0.25, 0.0, 10.0, "a perturbation ε, 0 to 10");
  g.omega =
      r.real("omega", 2.0 * kPi / 10.0, -1e6, 1e6, "an angular frequency in rad/s, |ω| <= 1e6");
}
void buildDoubleGyre(const FieldSpec& g, FlowSystem& flow) {
  flow.addField(std::make_unique<DoubleGyreField>(g.origin, g.xAxis, g.yAxis, g.size, g.amplitude,
                                                  g.epsilon, g.omega));
}

void parseUniform(TableReader& r, FieldSpec& g) {
  g.velocity = r.vec3("velocity", g.velocity, "a velocity [x, y, z] in m/s");
}
void buildUniform(const FieldSpec& g, FlowSystem& flow) {
  flow.addField(std::make_unique<UniformField>(g.velocity));
}

}  // namespace

const std::vector<FieldType>& fieldTypes() {
  static const std::vector<FieldType> types = {
      {"rotation", {"center", "axis", "omega"}, parseRotation, buildRotation},
      {"double-gyre",
       {"origin", "size", "x_axis", "y_axis", "amplitude", "epsilon", "omega"},
       parseDoubleGyre,
       buildDoubleGyre},
      {"uniform", {"velocity"}, parseUniform, buildUniform},
  };
  return types;
}

}  // namespace partsim
