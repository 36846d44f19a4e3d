// shader_sources.cpp — looks shaders up in the table cmake/EmbedShaders.cmake generates.
#include "render/shader_sources.h"

#include <map>
#include <string>

#include "core/error.h"

namespace partsim::embedded {
const std::map<std::string, std::string_view>& shaderTable();
}  // namespace partsim::embedded

namespace partsim {

std::string_view shaderSource(const std::string& fileName) {
  const auto& table = embedded::shaderTable();
  const auto it = table.find(fileName);
  if (it == table.end()) {
    std::string known;
    for (const auto& [name, source] : table) known += (known.empty() ? "" : ", ") + name;
    throw RunError("shader '" + fileName + "' is not embedded in this build (shaders/" + fileName +
                   " missing when it was built?); embedded: " + (known.empty() ? "none" : known));
  }
  return it->second;
}

}  // namespace partsim
