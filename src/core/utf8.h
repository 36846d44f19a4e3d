// utf8.h — UTF-8 validity, byte by byte (RFC 3629: no overlong forms, no surrogates, nothing
// above U+10FFFF), for the scene file guard and for quoting input in messages.
#pragma once

#include <cstddef>
#include <string_view>

namespace partsim {

// The length (1 to 4) of the valid UTF-8 character that starts at s[i], or 0 when the bytes
// there are not one (a stray continuation byte, a truncated or overlong sequence, a surrogate,
// a code point above U+10FFFF).
inline std::size_t utf8SequenceLength(std::string_view s, std::size_t i) {
  const auto b = [&](std::size_t k) {
    return i + k < s.size() ? static_cast<unsigned char>(s[i + k]) : 0u;
  };
  const auto cont = [&](std::size_t k) { return (b(k) & 0xC0u) == 0x80u; };
  const unsigned c = b(0);
  if (i >= s.size()) return 0;
  if (c < 0x80) return 1;
  if (c >= 0xC2 && c <= 0xDF) return cont(1) ? 2 : 0;
  if (c >= 0xE0 && c <= 0xEF) {  // E0: no overlong forms; ED: no surrogates
    const bool ok = c == 0xE0 ? b(1) >= 0xA0 : c == 0xED ? b(1) <= 0x9F : true;
    return ok && cont(1) && cont(2) ? 3 : 0;
  }
  if (c >= 0xF0 && c <= 0xF4) {  // F0: no overlong forms; F4: at most U+10FFFF
    const bool ok = c == 0xF0 ? b(1) >= 0x90 : c == 0xF4 ? b(1) <= 0x8F : true;
    return ok && cont(1) && cont(2) && cont(3) ? 4 : 0;
  }
  return 0;
}

}  // namespace partsim
