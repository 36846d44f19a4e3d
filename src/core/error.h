// error.h — the error types every layer throws, each carrying the process exit
// status of CONTRACT.md: 1 a failed run, 2 bad input or usage, 3 unstable simulation.
#pragma once

#include <stdexcept>
#include <string>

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

}  // namespace partsim
