// scene_types.h — the registry of [[force]], [[collider]] and [[field]] types. Each type is
// one entry: its `type` name, the keys it reads, how its table is read into the plain-data
// spec (scene_spec.h), and how that spec is built into the World. The parser and
// buildWorld() find types here, and the messages that list valid names take them from here.
//
// Adding a type: its simulator class (sim/), one entry in force_types.cpp,
// collider_types.cpp or field_types.cpp (with any new parameter as a field of the spec),
// a row in the type table of docs/scene-format.md, and its tests. tests/test_scene_registry
// checks every entry against the docs and parses and builds each one.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "scene/scene_spec.h"

namespace partsim {

class TableReader;  // scene/table_reader.h (toml++; internal to scene/)
class ParticleSystem;
class World;
class FlowSystem;

// What a [[force]] is built into.
struct ForceTarget {
  ParticleSystem& particles;
  std::uint64_t seed = 1;    // the scene seed
  std::uint64_t stream = 0;  // this [[force]]'s own random stream
  double gravity = 0.0;      // the largest |g| of the gravity forces built (for rest_speed)
};

template <class Spec, class Target>
struct SceneType {
  std::string name;               // its `type` value
  std::vector<std::string> keys;  // what parse reads besides `type` (and, for colliders, the
                                  // contact keys restitution and friction), in that order
  // Reads the table's keys into `spec` (whose `type` is set), validating each (InputError).
  void (*parse)(TableReader& r, Spec& spec);
  // Adds the simulator object(s) for `spec` to `target`.
  void (*build)(const Spec& spec, Target& target);
};

using ForceType = SceneType<ForceSpec, ForceTarget>;  // -> ParticleSystem::addForce
using ColliderType = SceneType<ColliderSpec, World>;  // -> World::colliders
using FieldType = SceneType<FieldSpec, FlowSystem>;   // -> FlowSystem::addField
const std::vector<ForceType>& forceTypes();           // force_types.cpp
const std::vector<ColliderType>& colliderTypes();     // collider_types.cpp
const std::vector<FieldType>& fieldTypes();           // field_types.cpp

// The names of `types`, in registry order (the order error messages list them in).
template <class T>
std::vector<std::string> typeNames(const std::vector<T>& types) {
  std::vector<std::string> names;
  for (const auto& t : types) names.push_back(t.name);
  return names;
}
// The entry named `name`, or nullptr.
template <class T>
const T* findType(const std::vector<T>& types, std::string_view name) {
  for (const auto& t : types)
    if (t.name == name) return &t;
  return nullptr;
}
// The entry named `name`; std::invalid_argument for a name no entry has (a SceneSpec that
// parseScene() did not make).
template <class T>
const T& typeNamed(const std::vector<T>& types, std::string_view name, const char* table) {
  if (const T* t = findType(types, name)) return *t;
  throw std::invalid_argument(std::string(table) + ": unknown type \"" + std::string(name) + "\"");
}

// The keys `parse` reads from an empty table, in order (for the tests: an entry's `keys`).
std::vector<std::string> keysReadBy(void (*parse)(TableReader&, ForceSpec&));
std::vector<std::string> keysReadBy(void (*parse)(TableReader&, ColliderSpec&));
std::vector<std::string> keysReadBy(void (*parse)(TableReader&, FieldSpec&));

}  // namespace partsim
