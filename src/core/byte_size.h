// byte_size.h — sizes as people write them: "5MB", "750 kB", "1.5GB", "1000000B" or a bare
// "1000000" (bytes). Units are decimal (kB = 1000 B, MB = 10^6 B, GB = 10^9 B), as disk and
// upload limits are; "KB" is read as kB. Used by `[video] max_size` and `--max-size`.
#pragma once

#include <charconv>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string_view>

namespace partsim {

// The size in bytes (rounded down), or nothing for text that is not a positive number with
// one of the units B, kB, KB, MB, GB (a space before the unit is allowed), or that exceeds
// 10^15 bytes (a petabyte: no video is that large).
inline std::optional<std::uint64_t> parseByteSize(std::string_view text) {
  double value = 0.0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value, std::chars_format::fixed);
  if (ec != std::errc() || text.empty() || text[0] == '-' || text[0] == '+') return std::nullopt;
  std::string_view unit(ptr, static_cast<std::size_t>(end - ptr));
  if (!unit.empty() && unit[0] == ' ') unit.remove_prefix(1);
  double scale = 0.0;
  if (unit.empty() || unit == "B")
    scale = 1.0;
  else if (unit == "kB" || unit == "KB")
    scale = 1e3;
  else if (unit == "MB")
    scale = 1e6;
  else if (unit == "GB")
    scale = 1e9;
  const double bytes = std::floor(value * scale);
  if (!(scale > 0.0) || !(bytes >= 1.0) || bytes > 1e15) return std::nullopt;
  return static_cast<std::uint64_t>(bytes);
}

}  // namespace partsim
