// staging_dir.h — all-or-nothing output for a render: files are written into a hidden
// staging folder inside the output folder and moved into place by publish() only when the
// whole run succeeded. Destroyed unpublished (an error, Ctrl-C), it removes the staging
// folder, so a failed run leaves the output folder as it was. The staging folder's name holds
// the host name and process id, so shards on several machines can share one output folder.
#pragma once

#include <string>

namespace partsim {

class StagingDir {
 public:
  // Creates `finalDir` (and parents) and the staging folder in it; InputError (exit 2)
  // naming the folder if either cannot be created or written.
  explicit StagingDir(std::string finalDir);
  ~StagingDir();
  StagingDir(const StagingDir&) = delete;
  StagingDir& operator=(const StagingDir&) = delete;

  const std::string& path() const { return staging_; }
  const std::string& finalDir() const { return final_; }
  // Moves every staged file in (each rename replaces a file of the same name atomically).
  // kReplaceFrames first removes the earlier run's frame_*.png from finalDir (a whole render);
  // kKeepOthers removes nothing (a shard of `render --frames A:B`: other shards' frames stay).
  enum class Publish { kReplaceFrames, kKeepOthers };
  void publish(Publish mode = Publish::kReplaceFrames);

 private:
  std::string final_, staging_;
  bool published_ = false;
};

}  // namespace partsim
