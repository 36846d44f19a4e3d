#include "io/staging_dir.h"

#include <signal.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <system_error>

#include "core/error.h"

namespace fs = std::filesystem;

namespace partsim {

namespace {

constexpr const char* kStagingPrefix = ".partsim-staging-";

// The process id that `name` = prefix + tag + "-<digits>" names, or 0.
pid_t stagingPid(const std::string& name, const std::string& stem) {
  if (name.size() <= stem.size() || name.compare(0, stem.size(), stem) != 0) return 0;
  long long pid = 0;
  for (std::size_t k = stem.size(); k < name.size(); ++k) {
    if (!std::isdigit(static_cast<unsigned char>(name[k])) || pid > 1'000'000'000) return 0;
    pid = 10 * pid + (name[k] - '0');
  }
  return static_cast<pid_t>(pid);
}

// `dir` as a path whose last part is the folder itself ("out/" -> "out").
fs::path folderPath(const std::string& dir) {
  fs::path p = fs::path(dir).lexically_normal();
  return p.has_filename() || !p.has_parent_path() ? p : p.parent_path();
}

// The outermost folder of `dir`'s path that does not exist yet ("" when `dir` exists).
std::string firstMissing(const fs::path& dir) {
  std::error_code ec;
  fs::path missing;
  for (fs::path p = dir; !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
    missing = p;
    if (p == p.parent_path()) break;
  }
  return missing.string();
}

}  // namespace

std::string stagingHostTag() {
  char h[256] = {};
  if (::gethostname(h, sizeof h - 1) != 0) return "host";
  std::string s(h);
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-') c = '_';
  return s.empty() ? "host" : s;
}

int removeStaleStaging(const std::string& dir, const std::string& prefix) {
  const std::string stem = prefix + stagingHostTag() + "-";
  int removed = 0;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    const pid_t pid = stagingPid(name, stem);
    if (pid <= 0 || pid == ::getpid() || !e.is_directory(ec)) continue;
    if (::kill(pid, 0) == 0 || errno != ESRCH) continue;  // alive (or not ours to signal)
    std::error_code rm;
    fs::remove_all(e.path(), rm);
    if (rm) continue;
    std::fprintf(stderr,
                 "partsim: removed the staging folder %s left by an earlier run (process %ld "
                 "of this host is gone)\n",
                 e.path().string().c_str(), static_cast<long>(pid));
    ++removed;
  }
  return removed;
}

StagingDir::StagingDir(std::string finalDir) : final_(std::move(finalDir)) {
  std::error_code ec;
  created_ = firstMissing(folderPath(final_));
  fs::create_directories(final_, ec);
  if (ec || !fs::is_directory(final_)) {
    const std::string why = ec ? ec.message() : std::string("not a directory");
    removeUnpublished();
    throw InputError("output folder " + final_ + ": cannot create it (" + why + ")");
  }
  removeStaleStaging(final_, kStagingPrefix);
  staging_ =
      (fs::path(final_) / (kStagingPrefix + stagingHostTag() + "-" + std::to_string(::getpid())))
          .string();
  fs::remove_all(staging_, ec);
  if (!fs::create_directory(staging_, ec) || ec) {
    const std::string why = ec.message();
    removeUnpublished();
    throw InputError("output folder " + final_ + ": not writable (" + why + ")");
  }
  // Probe an actual file write: a folder can accept mkdir and still refuse files (quota).
  const std::string probe = staging_ + "/.probe";
  if (!std::ofstream(probe).good()) {
    removeUnpublished();
    throw InputError("output folder " + final_ + ": not writable (cannot create files)");
  }
  fs::remove(probe, ec);
}

StagingDir::~StagingDir() { removeUnpublished(); }

void StagingDir::removeUnpublished() noexcept {
  std::error_code ec;
  if (!staging_.empty()) fs::remove_all(staging_, ec);
  if (published_ || created_.empty()) return;
  // The folders this run created, innermost first, each only when empty (a shard of another
  // process may have put its staging folder there meanwhile).
  const fs::path outermost(created_);
  for (fs::path p = folderPath(final_); !p.empty(); p = p.parent_path())
    if (!fs::remove(p, ec) || p == outermost || p == p.parent_path()) break;
}

void StagingDir::publish(Publish mode) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(final_, ec)) {
    if (mode == Publish::kKeepOthers) break;  // a shard: other shards' frames stay
    const std::string name = e.path().filename().string();
    if (e.is_regular_file() && name.rfind("frame_", 0) == 0 && e.path().extension() == ".png")
      fs::remove(e.path(), ec);
  }
  for (const auto& e : fs::directory_iterator(staging_)) {
    fs::rename(e.path(), fs::path(final_) / e.path().filename(), ec);
    if (ec)
      throw RunError("moving " + e.path().string() + " into " + final_ +
                     " failed: " + ec.message());
  }
  published_ = true;
}

}  // namespace partsim
