#include "io/staging_dir.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <system_error>

#include "core/error.h"

namespace fs = std::filesystem;

namespace partsim {

StagingDir::StagingDir(std::string finalDir) : final_(std::move(finalDir)) {
  std::error_code ec;
  fs::create_directories(final_, ec);
  if (ec || !fs::is_directory(final_))
    throw InputError("output folder " + final_ + ": cannot create it (" +
                     (ec ? ec.message() : std::string("not a directory")) + ")");
  char host[256] = {};
  if (::gethostname(host, sizeof host - 1) != 0) host[0] = '\0';
  std::string tag(host);
  for (char& c : tag)
    if (c == '/' || c == '.') c = '_';
  staging_ = (fs::path(final_) /
              (".partsim-staging-" + tag + (tag.empty() ? "" : "-") + std::to_string(::getpid())))
                 .string();
  fs::remove_all(staging_, ec);
  if (!fs::create_directory(staging_, ec) || ec)
    throw InputError("output folder " + final_ + ": not writable (" + ec.message() + ")");
  // Probe an actual file write: a folder can accept mkdir and still refuse files (quota).
  const std::string probe = staging_ + "/.probe";
  if (!std::ofstream(probe).good()) {
    fs::remove_all(staging_, ec);
    throw InputError("output folder " + final_ + ": not writable (cannot create files)");
  }
  fs::remove(probe, ec);
}

StagingDir::~StagingDir() {
  std::error_code ec;
  fs::remove_all(staging_, ec);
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
