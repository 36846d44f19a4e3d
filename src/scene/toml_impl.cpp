// toml_impl.cpp — toml++'s implementation (its parser), compiled once, with partsim's
// internal checks (scene/toml.h says why).
#define TOML_IMPLEMENTATION
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "scene/toml.h"

namespace partsim {

void tomlCheckFailed(const char* check, const char* file, int line) {
  const char* slash = std::strrchr(file, '/');
  const std::string what = std::string("toml++ internal check '") + check + "' failed at " +
                           (slash ? slash + 1 : file) + ":" + std::to_string(line);
#ifdef PARTSIM_FUZZING
  // tests/fuzz/: a finding. The guard let through an input that reaches a toml++ defect.
  std::fprintf(stderr, "%s\n", what.c_str());
  std::abort();
#else
  throw TomlCheckFailed(what);
#endif
}

}  // namespace partsim
