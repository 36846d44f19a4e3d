// toml.h — the one way partsim includes toml++ (internal to scene/). toml++'s parser is
// compiled from its headers once, in scene/toml_impl.cpp (TOML_HEADER_ONLY 0), and not taken
// from Debian's shared library, so that its internal checks behave as partsim defines them:
// TOML_ASSERT, TOML_ASSERT_ASSUME, TOML_ASSUME and TOML_UNREACHABLE call tomlCheckFailed(),
// which throws TomlCheckFailed (a scene error, exit 2). In the library they are compiled out
// under NDEBUG, or into __builtin_assume / __builtin_unreachable, where a check that fails is
// undefined behaviour: toml++ 3.3.0 reaches TOML_UNREACHABLE on some invalid input (the bytes
// CA 89 where a value starts) and fails an assertion on others ("[[&orce]]"). The guard
// (scene/toml_guard.h) refuses those inputs before the parser runs; these checks are the
// second line, for the defects nobody has found yet.
#pragma once

#include <stdexcept>

#undef TOML_HEADER_ONLY
#define TOML_HEADER_ONLY 0
#undef TOML_SHARED_LIB
#undef TOML_ENABLE_UNRELEASED_FEATURES
#define TOML_ENABLE_UNRELEASED_FEATURES 0  // TOML 1.0, as docs/scene-format.md says
#include <toml++/impl/preprocessor.h>      // the defaults, which the checks below replace

namespace partsim {

// A toml++ internal check failed on some input (a toml++ defect).
struct TomlCheckFailed : std::logic_error {
  using std::logic_error::logic_error;
};
// Throws TomlCheckFailed naming the check and its place in toml++ (scene/toml_impl.cpp).
[[noreturn]] void tomlCheckFailed(const char* check, const char* file, int line);

}  // namespace partsim

#undef TOML_ASSERT
#undef TOML_ASSERT_ASSUME
#undef TOML_ASSUME
#undef TOML_UNREACHABLE
#define TOML_ASSERT(expr) \
  ((expr) ? static_cast<void>(0) : ::partsim::tomlCheckFailed(#expr, __FILE__, __LINE__))
#define TOML_ASSERT_ASSUME(expr) TOML_ASSERT(expr)
#define TOML_ASSUME(...) TOML_ASSERT(__VA_ARGS__)
#define TOML_UNREACHABLE ::partsim::tomlCheckFailed("unreachable code", __FILE__, __LINE__)

#include <toml++/toml.h>
