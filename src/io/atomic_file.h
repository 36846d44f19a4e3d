// atomic_file.h — write-then-rename helpers shared by the PNG and video writers (internal
// to src/io). A file is written under a unique temporary name beside its final path
// ("<path>.<pid>-<n>.tmp") and renamed over the final path once complete, so a reader
// never sees half a file and a failed write leaves nothing behind.
#pragma once

#include <cstddef>
#include <string>

namespace partsim {

// A fresh temporary name in the same folder as `path`: "<path>.<pid>-<n>.tmp".
std::string tempPathFor(const std::string& path);

// Writes `size` bytes to a new temporary file beside `path` and returns its name.
// Throws RunError naming `path` and the reason; nothing is left behind on failure.
std::string writeTempFile(const std::string& path, const void* data, std::size_t size);

// Renames `tmp` over `path`. On failure removes `tmp` and throws RunError naming `path`.
void publishFile(const std::string& tmp, const std::string& path);

// Removes a file if it exists; never throws (for clean-up paths).
void removeQuietly(const std::string& path) noexcept;

// "No such file or directory" for an errno value (thread-safe).
std::string errnoText(int err);

}  // namespace partsim
