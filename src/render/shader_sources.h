// shader_sources.h — GLSL sources embedded from shaders/ at build time
// (cmake/EmbedShaders.cmake), looked up by file name, e.g. "sphere.vert.glsl".
#pragma once

#include <string>
#include <string_view>

namespace partsim {

// The source of an embedded shader; throws RunError naming the file if absent.
std::string_view shaderSource(const std::string& fileName);

}  // namespace partsim
