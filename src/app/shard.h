// shard.h — `render --shard`: which frames shard I of N draws, and where I and N come from
// (the command line, a Slurm job array, a Kubernetes Indexed Job).
//
// Shard I of N draws frames floor(I·F/N) .. floor((I+1)·F/N) − 1 of the F frames: a function
// of I, N and F only, so shards 0 .. N−1 cover every frame exactly once whatever order they
// run in, whichever subset is re-run, and on whichever machines. Shards differ in length by
// at most one frame; with N > F some are empty (they draw nothing and succeed).
#pragma once

#include <cstdio>
#include <string>

#include "app/pipeline.h"

namespace partsim {

struct ShardFrames {
  int first = 0, last = -1;  // inclusive; last < first: the shard is empty
};
// The frames of shard `index` of `count` among `frames` (see above).
ShardFrames shardFrames(int index, int count, int frames);

// The value of --shard into opt.shardIndex, opt.shardCount and opt.shardOrigin; `env` reads
// an environment variable (nullptr when unset; std::getenv by default). Accepted:
//   I/N      shard I of N, 0 <= I < N
//   slurm    a job array --array=MIN-MAX[:STEP]: I = (SLURM_ARRAY_TASK_ID − _MIN) / _STEP,
//            N = SLURM_ARRAY_TASK_COUNT (checked against _MAX: the array must be that range)
//   slurm/N  I = SLURM_ARRAY_TASK_ID: any subset of task ids 0 .. N−1 (--array=2,5 re-runs
//            shards 2 and 5 of N)
//   k8s/N    I = JOB_COMPLETION_INDEX of a Kubernetes Indexed Job of N completions
// Anything else, a missing or malformed variable, or an index outside 0 .. N−1 is an
// InputError naming --shard, the variables and their values.
using EnvLookup = const char* (*)(const char*);
void parseShard(const std::string& text, RunOptions& opt, EnvLookup env = nullptr);

// With --shard, turns the shard into opt's frame range (opt.partial, firstFrame, lastFrame)
// for a run of `frames` frames; false when the shard is empty (nothing to draw).
bool applyShard(RunOptions& opt, int frames);

// "  shard      2 of 4: frames 16..23 of 31 (SLURM_ARRAY_TASK_ID=4 ...)" for the summary;
// nothing without --shard.
void printShardLine(std::FILE* out, const RunOptions& opt, int frames);

}  // namespace partsim
