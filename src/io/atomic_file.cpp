#include "io/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <system_error>

#include "core/error.h"

namespace partsim {

std::string errnoText(int err) { return std::generic_category().message(err); }

std::string tempPathFor(const std::string& path) {
  static std::atomic<unsigned long> counter{0};
  return path + "." + std::to_string(static_cast<long>(::getpid())) + "-" +
         std::to_string(counter.fetch_add(1)) + ".tmp";
}

void removeQuietly(const std::string& path) noexcept { ::unlink(path.c_str()); }

std::string writeTempFile(const std::string& path, const void* data, std::size_t size) {
  const std::string tmp = tempPathFor(path);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) {
    const int err = errno;
    throw RunError("cannot write '" + path + "': " + errnoText(err));
  }
  const auto* p = static_cast<const char*>(data);
  std::size_t left = size;
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      removeQuietly(tmp);
      throw RunError("cannot write '" + path + "': " + errnoText(err));
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0) {
    const int err = errno;
    removeQuietly(tmp);
    throw RunError("cannot write '" + path + "': " + errnoText(err));
  }
  return tmp;
}

void publishFile(const std::string& tmp, const std::string& path) {
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    removeQuietly(tmp);
    throw RunError("cannot write '" + path + "': rename failed: " + errnoText(err));
  }
}

}  // namespace partsim
