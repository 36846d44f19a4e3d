#include "scene/scene_types.h"

#include "scene/table_reader.h"

namespace partsim {
namespace {

template <class Spec>
std::vector<std::string> keysOf(void (*parse)(TableReader&, Spec&)) {
  const toml::table empty;
  TableReader r(empty, "", "");
  Spec spec;
  parse(r, spec);
  return r.known();
}

}  // namespace

std::vector<std::string> keysReadBy(void (*parse)(TableReader&, ForceSpec&)) {
  return keysOf(parse);
}
std::vector<std::string> keysReadBy(void (*parse)(TableReader&, ColliderSpec&)) {
  return keysOf(parse);
}
std::vector<std::string> keysReadBy(void (*parse)(TableReader&, FieldSpec&)) {
  return keysOf(parse);
}

}  // namespace partsim
