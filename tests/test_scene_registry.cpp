// test_scene_registry.cpp — the registry of [[force]], [[collider]] and [[field]] types
// (scene/scene_types.h): every entry is documented in docs/scene-format.md with its keys,
// reads exactly the keys it declares, parses from a minimal table and builds its simulator
// object; messages about unknown names list exactly the registered ones, and the [solver]
// and [compare] names are the solver registry's.
#include <gtest/gtest.h>

#include <set>
#include <sstream>

#include "scene/scene_types.h"
#include "solvers/integrator.h"
#include "test_helpers.h"

using namespace partsim;
using testutil::errorOf;
using testutil::kHead;
using testutil::worldOf;

namespace {

std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : " | ") + n;
  return s;
}

// The part of docs/scene-format.md from the line `heading` to the next "## " heading.
std::string docSection(const std::string& heading) {
  std::istringstream in(
      testutil::readFile(std::string(PARTSIM_SOURCE_DIR) + "/docs/scene-format.md"));
  std::string line, section;
  bool inside = false;
  while (std::getline(in, line)) {
    if (line.rfind("## ", 0) == 0) {
      if (inside) break;
      inside = line.rfind(heading, 0) == 0;
    }
    if (inside) section += line + "\n";
  }
  return section;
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
