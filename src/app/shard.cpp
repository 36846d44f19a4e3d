// shard.cpp — `render --shard`: shard I of N as a frame range, I and N from the command line
// or from the environment of a Slurm array task or a Kubernetes Indexed Job.
#include "app/shard.h"

#include <charconv>
#include <cstdio>
#include <cstdlib>

#include "core/error.h"
#include "scene/scene_spec.h"

namespace partsim {

namespace {

// A whole non-negative decimal number, or -1.
long long wholeNumber(const std::string& s) {
  long long v = -1;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || r.ec != std::errc() || r.ptr != s.data() + s.size() || v < 0) return -1;
  return v;
}

const char* processEnv(const char* name) { return std::getenv(name); }

[[noreturn]] void bad(const std::string& text, const std::string& why) {
  throw InputError("--shard " + text + ": " + why);
}

// Environment variables as numbers; a variable that is missing or not a number is an error
// naming it, unless a fallback is given.
class ShardEnv {
 public:
  ShardEnv(const std::string& text, EnvLookup env) : text_(text), env_(env) {}

  long long need(const char* name, const char* hint) const {
    const char* v = env_(name);
    if (v == nullptr) bad(text_, std::string(name) + " is not set (" + hint + ")");
    return number(name, v);
  }
  long long get(const char* name, long long fallback) const {
    const char* v = env_(name);
    return v == nullptr ? fallback : number(name, v);
  }

 private:
  long long number(const char* name, const char* v) const {
    const long long n = wholeNumber(v);
    if (n < 0) bad(text_, std::string(name) + "=\"" + v + "\" is not a whole number >= 0");
    return n;
  }
  const std::string& text_;
  EnvLookup env_;
};

// "N" of "slurm/N" or "k8s/N" (or of "I/N"): a count of shards.
int shardCount(const std::string& text, const std::string& n) {
  const long long count = wholeNumber(n);
  if (count < 1 || count > SceneLimits::kMaxFrames)
    bad(text, "expected a shard count N of 1 to " + std::to_string(SceneLimits::kMaxFrames) +
                  " after the '/', got \"" + n + "\"");
  return static_cast<int>(count);
}

void setShard(RunOptions& opt, const std::string& text, long long index, int count,
              const std::string& origin) {
  if (index >= count)
    bad(text, "shard index " + std::to_string(index) + " is not below the shard count " +
                  std::to_string(count) + (origin.empty() ? "" : " (" + origin + ")") +
                  ": shards are numbered 0 to N-1");
  opt.shardIndex = static_cast<int>(index);
  opt.shardCount = count;
  opt.shardOrigin = origin;
}

// --shard slurm: the task's place in the array MIN-MAX:STEP, which must be that whole range.
void slurmArrayShard(const std::string& text, const ShardEnv& env, RunOptions& opt) {
  const char* hint = "run it as a task of a Slurm job array: sbatch --array=0-K";
  const long long id = env.need("SLURM_ARRAY_TASK_ID", hint);
  const long long min = env.need("SLURM_ARRAY_TASK_MIN", hint);
  const long long max = env.need("SLURM_ARRAY_TASK_MAX", hint);
  const long long step = env.get("SLURM_ARRAY_TASK_STEP", 1);
  const long long span = step > 0 && max >= min ? (max - min) / step + 1 : -1;
  const long long count = env.get("SLURM_ARRAY_TASK_COUNT", span);
  const std::string origin = "SLURM_ARRAY_TASK_ID=" + std::to_string(id) +
                             " _MIN=" + std::to_string(min) + " _MAX=" + std::to_string(max) +
                             " _STEP=" + std::to_string(step) + " _COUNT=" + std::to_string(count);
  if (span < 1 || id < min || id > max || (id - min) % step != 0)
    bad(text, "the task id is not in the array MIN-MAX:STEP (" + origin + ")");
  if (count != span)
    bad(text, "the array is not the whole range MIN-MAX:STEP (" + origin +
                  "): a list of ids or a re-submitted part of an array; give the shard count, "
                  "--shard slurm/N, and task ids are then the shard indices 0 to N-1");
  if (count == 1 && id != 0)
    bad(text, "a one-task array (" + origin + ") would draw every frame as shard 0 of 1; to " +
                  "re-run shard " + std::to_string(id) + " of N give --shard slurm/N or --shard " +
                  std::to_string(id) + "/N");
  setShard(opt, text, (id - min) / step, static_cast<int>(count), origin);
}

}  // namespace

ShardFrames shardFrames(int index, int count, int frames) {
  const long long f = frames;
  return {static_cast<int>(index * f / count), static_cast<int>((index + 1) * f / count - 1)};
}

void parseShard(const std::string& text, RunOptions& opt, EnvLookup env) {
  const ShardEnv vars(text, env != nullptr ? env : processEnv);
  const auto slash = text.find('/');
  const std::string head = text.substr(0, slash);
  const std::string tail = slash == std::string::npos ? "" : text.substr(slash + 1);
  if (text == "slurm") return slurmArrayShard(text, vars, opt);
  if (slash == std::string::npos)
    bad(text, "expected I/N (shard I of N, 0-based), slurm, slurm/N or k8s/N");
  const int count = shardCount(text, tail);
  if (head == "slurm") {
    const long long id = vars.need("SLURM_ARRAY_TASK_ID", "run it as a Slurm array task");
    return setShard(opt, text, id, count, "SLURM_ARRAY_TASK_ID=" + std::to_string(id));
  }
  if (head == "k8s") {
    const long long id = vars.need("JOB_COMPLETION_INDEX",
                                   "run it in a Kubernetes Job with completionMode: Indexed");
    return setShard(opt, text, id, count, "JOB_COMPLETION_INDEX=" + std::to_string(id));
  }
  const long long index = wholeNumber(head);
  if (index < 0) bad(text, "expected I/N with a shard index I >= 0, got \"" + head + "\"");
  setShard(opt, text, index, count, "");
}

bool applyShard(RunOptions& opt, int frames) {
  if (opt.shardCount == 0) return true;
  const ShardFrames s = shardFrames(opt.shardIndex, opt.shardCount, frames);
  if (s.last < s.first) return false;
  opt.partial = true;
  opt.firstFrame = s.first;
  opt.lastFrame = s.last;
  return true;
}

void printShardLine(std::FILE* out, const RunOptions& opt, int frames) {
  if (opt.shardCount == 0) return;
  const ShardFrames s = shardFrames(opt.shardIndex, opt.shardCount, frames);
  std::fprintf(out, "  %-10s %d of %d: ", "shard", opt.shardIndex, opt.shardCount);
  if (s.last < s.first)
    std::fprintf(out, "no frames (%d frames in all)", frames);
  else
    std::fprintf(out, "frames %d..%d of %d", s.first, s.last, frames);
  if (!opt.shardOrigin.empty()) std::fprintf(out, " (%s)", opt.shardOrigin.c_str());
  std::fprintf(out, "\n");
}

}  // namespace partsim
