// toml_scalar.h — whether a token is a TOML 1.0 number, boolean, date or time, by the grammar
// of toml.io/en/v1.0.0 (its ABNF), not by its range (a 13th month, an integer beyond 64 bits:
// toml++ reports those). Internal to scene/: the guard (toml_guard.h) refuses an invalid one
// itself, since toml++ 3.3.0 reads some of them into its internal assertions.
#pragma once

#include <string_view>

namespace partsim {

// `token`: the value's characters, without the blanks around it.
bool isTomlScalar(std::string_view token);

}  // namespace partsim
