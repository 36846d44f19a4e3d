// error.h — the error types every layer throws, each carrying the process exit
// status of CONTRACT.md: 1 a failed run, 2 bad input or usage, 3 unstable simulation,
// 128 + the signal for a run stopped by Ctrl-C or SIGTERM. quoteForMessage() makes text
// taken from the input safe to print in a message.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>

#include "core/utf8.h"

namespace partsim {

enum ExitCode : int { kExitOk = 0, kExitFailed = 1, kExitBadInput = 2, kExitUnstable = 3 };

class Error : public std::runtime_error {
 public:
  Error(const std::string& what, int exitCode) : std::runtime_error(what), exitCode_(exitCode) {}
  int exitCode() const { return exitCode_; }

 private:
  int exitCode_;
};

// Bad input or usage: a scene error, a missing file, an unwritable folder (exit 2).
class InputError : public Error {
 public:
  explicit InputError(const std::string& what) : Error(what, kExitBadInput) {}
};

// The simulation produced NaN/Inf or blew up (exit 3).
class UnstableError : public Error {
 public:
  explicit UnstableError(const std::string& what) : Error(what, kExitUnstable) {}
};

// Anything else that made a run fail: GL errors, encoder failures, I/O errors (exit 1).
class RunError : public Error {
 public:
  explicit RunError(const std::string& what) : Error(what, kExitFailed) {}
};

// A run stopped on request (core/stop_flag.h: Ctrl-C, SIGTERM) while it was computing: exit
// status 128 + the signal, as a shell reports a process killed by it.
class InterruptedError : public Error {
 public:
  InterruptedError(const std::string& what, int signal) : Error(what, 128 + signal) {}
};

// `text` as a quoted, printable string for an error message: at most `maxBytes` of it (cut at
// a character boundary, then "…" and the full length in bytes), with '"', '\\' and control
// characters escaped (\n, \t, \r, \xHH; a NUL is \x00) and every byte that is not part of
// valid UTF-8 as \xHH. A 20 MB name or raw NUL bytes never reach the terminal.
inline std::string quoteForMessage(std::string_view text, std::size_t maxBytes = 80) {
  static const char* const hex = "0123456789abcdef";
  std::string out = "\"";
  std::size_t i = 0;
  while (i < text.size() && i < maxBytes) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c >= 0x80) {
      const std::size_t n = utf8SequenceLength(text, i);
      if (n > 0 && i + n <= maxBytes) {
        out.append(text.substr(i, n));
        i += n;
        continue;
      }
      if (n > 0) break;  // a character that would cross the cut
    }
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c < 0x20 || c >= 0x7F) {
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 0xFu];
    } else {
      out += static_cast<char>(c);
    }
    ++i;
  }
  out += '"';
  if (i < text.size()) out += "\u2026 (" + std::to_string(text.size()) + " bytes)";
  return out;
}

}  // namespace partsim
