// staging_dir.h — all-or-nothing output for a render: files are written into a hidden
// staging folder inside the output folder and moved into place by publish() only when the
// whole run succeeded. Destroyed unpublished (an error, Ctrl-C), it removes the staging
// folder, and the output folder too when this run created it (and it is empty), so a failed
// run leaves the file system as it was. The staging folder's name holds the host name and
// process id (".partsim-staging-<host>-<pid>"), so shards on several machines can share one
// output folder, and a later run can tell a leftover (SIGKILL, the OOM killer, a power cut)
// from a live run's folder: removeStaleStaging().
#pragma once

#include <string>

namespace partsim {

// This host's part of staging names: its name with every character but letters, digits and
// '-' replaced by '_' ("host" when it has none).
std::string stagingHostTag();

// Removes the folders named `prefix` + stagingHostTag() + "-<pid>" in `dir` whose process is
// gone (kill(pid, 0) fails with ESRCH), each with a line on stderr naming it. Folders of other
// hosts, and of a process id that a live process holds (also one that reused it), stay.
// Returns how many were removed.
int removeStaleStaging(const std::string& dir, const std::string& prefix);

class StagingDir {
 public:
  // Creates `finalDir` (and parents) and the staging folder in it, after removing the stale
  // staging folders of this host there; InputError (exit 2) naming the folder if either cannot
  // be created or written.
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
  void removeUnpublished() noexcept;  // the staging folder, and what this run created
  std::string final_, staging_;
  std::string created_;  // the outermost folder of finalDir's path this run created, or ""
  bool published_ = false;
};

}  // namespace partsim
