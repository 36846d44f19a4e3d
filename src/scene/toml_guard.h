// toml_guard.h — what a scene file's text must pass before toml++ parses it (internal to
// scene/). toml++ 3.3.0 (Debian 12) recurses once per level of the table tree it builds, with
// no bound, in its region update and its destructors, so a dotted key of 40 000 parts (80 KB)
// overflowed the stack; and some invalid input reaches its internal checks (a table header
// that starts with no key, non-ASCII bytes where a value starts) instead of a parse error.
//
// guardTomlText scans the text once with the part of TOML's grammar that decides where keys,
// strings, comments and brackets are (TOML 1.0: toml.io/en/v1.0.0), and refuses, as
// "file:line:column: <what>" (InputError, exit 2):
//   - a file over TomlLimits::kMaxFileBytes, a line over kMaxLineBytes, bytes that are not
//     UTF-8;
//   - a key or table name of more than kMaxKeyParts dotted parts, arrays and inline tables
//     nested more than kMaxNesting deep (so the table tree toml++ builds is at most
//     2 kMaxKeyParts + kMaxNesting levels deep);
//   - invalid TOML that toml++ 3.3.0 reads into its internal assertions or unreachable code
//     instead of reporting it: a key position that holds no key (a bare key character or a
//     quote; "[[&orce]]", "[[[x]]"), a non-ASCII character outside strings and comments, a
//     '}' where an array expects a value, a number, boolean, date or time that breaks TOML's
//     grammar (toml_scalar.h) or does not end where a value ends, an escaped non-ASCII
//     character in a multi-line string;
//   - and one valid construct it cannot read: some non-ASCII characters right after a
//     line-ending backslash in a multi-line string (Scanner::multiLineEscape).
// At the first other place where the text breaks TOML's grammar the scan stops and returns:
// toml++ stops at that place too, with its own message (tests/fuzz/ checks that it does).
// Most of these were found by fuzzing (tests/fuzz/regressions/).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace partsim {

// The documented limits of a scene file (docs/scene-format.md). A partsim scene needs
// two key parts ([table] key, or table.key) and two levels of arrays ([[i, j], ...]).
struct TomlLimits {
  static constexpr std::size_t kMaxFileBytes = std::size_t{16} << 20;  // 16 MiB
  static constexpr std::size_t kMaxLineBytes = std::size_t{1} << 20;   // 1 MiB
  static constexpr int kMaxKeyParts = 8;
  static constexpr int kMaxNesting = 32;
};

struct TomlGuardResult {
  bool complete = true;       // the whole text was scanned
  std::size_t stoppedAt = 0;  // else: the byte offset where it breaks TOML's grammar
};

// Throws InputError "path:line:column: ..." for what the header lists.
TomlGuardResult guardTomlText(std::string_view text, const std::string& path);

}  // namespace partsim
