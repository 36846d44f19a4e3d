// test_scene_registry.cpp — the registry of [[force]], [[collider]] and [[field]] types
// (scene/scene_types.h): every entry is documented in docs/scene-format.md with its keys,
// reads exactly the keys it declares, parses from a minimal table and builds its simulator
// object; messages about unknown names list exactly the registered ones, and the [solver]
// and [compare] names are the solver registry's.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <sstream>

#include "scene/scene_types.h"
#include "solvers/integrator.h"
#include "test_helpers.h"

using namespace partsim;
using testutil::docSection;
using testutil::errorOf;
using testutil::kHead;
using testutil::worldOf;

namespace {

std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : " | ") + n;
  return s;
}

// The row of the section's type table for `name`: the line that starts | `"name"` |.
std::string docRow(const std::string& section, const std::string& name) {
  std::istringstream in(section);
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("| `\"" + name + "\"` |", 0) == 0) return line;
  return {};
}

// Every entry has a row in its section, and the row names each of its keys (`key = ...`).
template <class T>
void expectDocumented(const std::vector<T>& types, const std::string& heading) {
  const std::string section = docSection(heading);
  ASSERT_FALSE(section.empty()) << "no section " << heading << " in docs/scene-format.md";
  for (const auto& t : types) {
    const std::string row = docRow(section, t.name);
    EXPECT_FALSE(row.empty()) << heading << ": type \"" << t.name << "\" has no row";
    for (const auto& key : t.keys)
      EXPECT_TRUE(row.find("`" + key + " ") != std::string::npos ||
                  row.find("`" + key + "`") != std::string::npos)
          << heading << " \"" << t.name << "\": key " << key << " is not documented";
  }
}

// Names are unique, and each entry's `keys` are what its parse function reads.
template <class T>
void expectConsistent(const std::vector<T>& types) {
  ASSERT_FALSE(types.empty());
  std::set<std::string> seen;
  for (const auto& t : types) {
    EXPECT_TRUE(seen.insert(t.name).second) << "type \"" << t.name << "\" registered twice";
    EXPECT_EQ(keysReadBy(t.parse), t.keys) << "type \"" << t.name << "\"";
    EXPECT_EQ(findType(types, t.name), &t);
  }
  EXPECT_EQ(findType(types, "no-such-type"), nullptr);
}

}  // namespace

TEST(SceneRegistry, EveryTypeIsDocumentedWithItsKeys) {
  expectDocumented(forceTypes(), "## `[[force]]`");
  expectDocumented(colliderTypes(), "## `[[collider]]`");
  expectDocumented(fieldTypes(), "## `[[field]]`");
}

TEST(SceneRegistry, EntriesAreUniqueAndDeclareTheKeysTheyRead) {
  expectConsistent(forceTypes());
  expectConsistent(colliderTypes());
  expectConsistent(fieldTypes());
}

TEST(SceneRegistry, EachForceTypeParsesAndBuildsOneForce) {
  for (const auto& t : forceTypes()) {
    const std::string text = kHead +
                             "[[particle]]\n[[particle]]\nposition = [1.0, 0.0, 0.0]\n"
                             "[[force]]\ntype = \"" +
                             t.name + "\"\n[[force]]\ntype = \"" + t.name + "\"\n";
    const SceneSpec s = parseSceneText(text, "t.toml");
    ASSERT_EQ(s.forces.size(), 2u) << t.name;
    EXPECT_EQ(s.forces[0].type, t.name);
    const auto w = buildWorld(s);
    ASSERT_EQ(w->particles.forces().size(), 2u) << t.name;
    EXPECT_EQ(w->particles.forces()[0]->name(), t.name);  // the run summary's effect name
    EXPECT_TRUE(w->colliders.empty());
  }
}

TEST(SceneRegistry, EachColliderTypeParsesAndBuildsOneCollider) {
  for (const auto& t : colliderTypes()) {
    const auto w = worldOf(kHead + "[[particle]]\n[[collider]]\ntype = \"" + t.name + "\"\n");
    EXPECT_EQ(w->colliders.size(), 1u) << t.name;
    EXPECT_TRUE(w->particles.forces().empty()) << t.name;
    EXPECT_TRUE(w->shownSpheres.empty()) << t.name;  // show = false by default
    EXPECT_TRUE(w->shownBoxes.empty()) << t.name;
    EXPECT_TRUE(w->shownPlanes.empty()) << t.name;
  }
}

TEST(SceneRegistry, EachFieldTypeParsesAndBuildsOneField) {
  for (const auto& t : fieldTypes()) {
    const auto w = worldOf(kHead + "[[particle]]\n[[field]]\ntype = \"" + t.name + "\"\n");
    ASSERT_NE(w->flow, nullptr) << t.name;
    EXPECT_EQ(w->flow->fields().size(), 1u) << t.name;
    EXPECT_TRUE(w->particles.forces().empty()) << t.name;
  }
}

TEST(SceneRegistry, UnknownAndMissingTypesListExactlyTheRegisteredNames) {
  const std::pair<const char*, std::vector<std::string>> kinds[] = {
      {"[[force]]", typeNames(forceTypes())},
      {"[[collider]]", typeNames(colliderTypes())},
      {"[[field]]", typeNames(fieldTypes())}};
  for (const auto& [table, names] : kinds) {
    EXPECT_EQ(errorOf(kHead + table + "\ntype = \"zzzzzzzzzzzz\"\n"),
              std::string("bad.toml:4:8: ") + table + " type: expected one of " + joined(names) +
                  ", got \"zzzzzzzzzzzz\"");
    EXPECT_EQ(errorOf(kHead + table + "\n"), std::string("bad.toml:3:1: ") + table +
                                                 ": missing required key 'type' (" + joined(names) +
                                                 ")");
  }
}

TEST(SceneRegistry, BuildingAnUnregisteredTypeIsAnError) {
  SceneSpec s = parseSceneText(kHead, "ok.toml");
  s.forces.push_back(ForceSpec{});
  s.forces.back().type = "no-such-force";
  EXPECT_THROW(buildWorld(s), std::invalid_argument);
}

TEST(SceneRegistry, SolverNamesAreTheSolverRegistrys) {
  const std::string bad = "\"zzzzzzzzzzzz\"";
  EXPECT_EQ(errorOf(kHead + "[solver]\nintegrator = " + bad + "\n"),
            "bad.toml:4:14: [solver] integrator: expected one of " + joined(integratorNames()) +
                ", got " + bad);
  EXPECT_EQ(errorOf(kHead + "[solver]\ncg_preconditioner = " + bad + "\n"),
            "bad.toml:4:21: [solver] cg_preconditioner: expected one of " +
                joined(cgPreconditionerNames()) + ", got " + bad);
  EXPECT_EQ(errorOf(kHead + "[compare]\nintegrators = [" + bad + "]\n"),
            "bad.toml:4:16: [compare] integrators: expected one of " + joined(integratorNames()) +
                ", got " + bad);
  for (const auto& name : integratorNames()) {
    EXPECT_EQ(
        parseSceneText(kHead + "[solver]\nintegrator = \"" + name + "\"\n", "ok.toml").integrator,
        name);
    SceneSpec s = parseSceneText(kHead, "ok.toml");
    s.integrator = name;
    EXPECT_NO_THROW(validateOverrides(s)) << name;
  }
  for (const auto& name : cgPreconditionerNames())
    EXPECT_EQ(parseSceneText(kHead + "[solver]\ncg_preconditioner = \"" + name + "\"\n", "ok.toml")
                  .cgPreconditioner,
              name);
  SceneSpec s = parseSceneText(kHead, "ok.toml");
  s.integrator = "zzzzzzzzzzzz";
  try {
    validateOverrides(s);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "--integrator: unknown integrator " + bad + " (" + joined(integratorNames()) + ")");
  }
}

// show = true: a box is drawn draw_margin beyond its surface on the illegal side (a container
// larger, a solid block smaller) with its opacity (default: 0.15 for a container, 1 solid); a
// plane as a patch centred on `point`, its edges u (across) and v (up the slope) perpendicular
// to the normal and to each other, half the `size` long.
TEST(SceneRegistry, ShownBoxesAndPlanesBecomeTheirDrawData) {
  const auto w = worldOf(kHead + R"([[collider]]
type = "box"
min = [-1.0, 0.0, -1.0]
max = [1.0, 2.0, 1.0]
show = true
draw_margin = 0.1
[[collider]]
type = "box"
min = [0.0, 0.0, 0.0]
max = [1.0, 0.5, 1.0]
inside = false
show = true
draw_margin = 0.1
color = [0.2, 0.3, 0.4]
[[collider]]
type = "plane"
point = [0.0, 1.0, 2.0]
normal = [0.0, 1.0, 1.0]
show = true
size = [3.0, 1.0]
opacity = 0.5
[[collider]]
type = "plane"
)");
  ASSERT_EQ(w->shownBoxes.size(), 2u);
  const BoxDraw& tank = w->shownBoxes[0];
  EXPECT_FLOAT_EQ(tank.min[1], -0.1f);
  EXPECT_FLOAT_EQ(tank.max[0], 1.1f);
  EXPECT_FLOAT_EQ(tank.opacity, 0.15f);
  const BoxDraw& block = w->shownBoxes[1];
  EXPECT_FLOAT_EQ(block.min[1], 0.1f);
  EXPECT_FLOAT_EQ(block.max[1], 0.4f);
  EXPECT_FLOAT_EQ(block.opacity, 1.0f);
  EXPECT_EQ(block.color, (std::array<float, 3>{0.2f, 0.3f, 0.4f}));
  ASSERT_EQ(w->shownPlanes.size(), 1u);  // the second plane is not shown
  const PlaneDraw& p = w->shownPlanes[0];
  EXPECT_EQ(p.center, (std::array<float, 3>{0.0f, 1.0f, 2.0f}));
  const auto dot = [](const std::array<float, 3>& a, const std::array<float, 3>& b) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  };
  const std::array<float, 3> n{0.0f, 0.70710678f, 0.70710678f};
  EXPECT_NEAR(std::sqrt(dot(p.u, p.u)), 1.5, 1e-6);
  EXPECT_NEAR(std::sqrt(dot(p.v, p.v)), 0.5, 1e-6);
  EXPECT_NEAR(dot(p.u, n), 0.0, 1e-6);
  EXPECT_NEAR(dot(p.v, n), 0.0, 1e-6);
  EXPECT_NEAR(dot(p.u, p.v), 0.0, 1e-6);
  EXPECT_NEAR(p.u[1], 0.0, 1e-6) << "the width runs across the slope";
  EXPECT_FLOAT_EQ(p.opacity, 0.5f);
  EXPECT_EQ(w->colliders.size(), 4u);
}

TEST(SceneRegistry, DrawingKeysOfBoxesAndPlanesAreValidated) {
  const std::string box = kHead + "[[collider]]\ntype = \"box\"\n";
  EXPECT_CONTAINS(errorOf(box + "opacity = 1.5\n"),
                  "bad.toml:5:11: [[collider]] opacity: expected an opacity in [0, 1], got 1.5");
  EXPECT_CONTAINS(errorOf(box + "inside = false\nmax = [1.0, 0.4, 1.0]\ndraw_margin = 0.2\n"),
                  "bad.toml:7:15: [[collider]] draw_margin: expected less than half the solid "
                  "box's smallest edge (0.4 m), got 0.2");
  const std::string plane = kHead + "[[collider]]\ntype = \"plane\"\n";
  EXPECT_CONTAINS(errorOf(plane + "size = [1.0]\n"),
                  "bad.toml:5:8: [[collider]] size: expected a patch size [width, height] in "
                  "metres, each > 0, got an array of 1");
  EXPECT_CONTAINS(errorOf(plane + "size = [1.0, -2.0]\n"), "bad.toml:5:14: [[collider]] size:");
  EXPECT_CONTAINS(errorOf(plane + "sizes = [1.0, 2.0]\n"), "did you mean 'size'?");
}
