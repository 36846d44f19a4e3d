// test_shard.cpp — `render --shard` (app/shard.h): shards 0..N-1 cover every frame exactly once
// for any frame count and shard count, and the shard index and count are read correctly from a
// Slurm job array (also stepped and 1-based arrays) and a Kubernetes Indexed Job, with the
// arrays whose ids cannot be mapped to shards (lists, one re-submitted task) refused.
#include <gtest/gtest.h>

#include <map>
#include <string>

#include "app/shard.h"
#include "core/error.h"
#include "test_helpers.h"

using namespace partsim;

namespace {

std::map<std::string, std::string> gEnv;  // the environment parseShard sees

const char* fakeEnv(const char* name) {
  const auto it = gEnv.find(name);
  return it == gEnv.end() ? nullptr : it->second.c_str();
}

RunOptions parsed(const std::string& text) {
  RunOptions opt;
  parseShard(text, opt, fakeEnv);
  return opt;
}

// The InputError message of --shard `text` (empty when it was accepted).
std::string refusal(const std::string& text) {
  try {
    parsed(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

void slurmArray(long long id, long long min, long long max, long long step, long long count) {
  gEnv = {{"SLURM_ARRAY_TASK_ID", std::to_string(id)},
          {"SLURM_ARRAY_TASK_MIN", std::to_string(min)},
          {"SLURM_ARRAY_TASK_MAX", std::to_string(max)},
          {"SLURM_ARRAY_TASK_STEP", std::to_string(step)},
          {"SLURM_ARRAY_TASK_COUNT", std::to_string(count)}};
}

}  // namespace

TEST(Shard, ShardsCoverEveryFrameExactlyOnceInOrder) {
  for (int frames = 1; frames <= 70; ++frames)
    for (int count = 1; count <= 80; ++count) {
      int next = 0, shortest = frames, longest = 0;
      for (int i = 0; i < count; ++i) {
        const ShardFrames s = shardFrames(i, count, frames);
        ASSERT_EQ(s.first, next) << "shard " << i << " of " << count << ", " << frames << " frames";
        ASSERT_GE(s.last, s.first - 1);
        const int length = s.last - s.first + 1;
        shortest = std::min(shortest, length);
        longest = std::max(longest, length);
        next = s.last + 1;
      }
      EXPECT_EQ(next, frames) << count << " shards of " << frames << " frames";
      EXPECT_LE(longest - shortest, 1) << count << " shards of " << frames << " frames";
    }
  // Large counts do not overflow: the last shard of a million frames ends at the last frame.
  EXPECT_EQ(shardFrames(999'999, 1'000'000, 1'000'000).last, 999'999);
}

TEST(Shard, ApplyShardSetsTheRangeAndReportsEmptyShards) {
  RunOptions opt = parsed("2/4");
  ASSERT_TRUE(applyShard(opt, 31));
  EXPECT_TRUE(opt.partial);
  EXPECT_EQ(opt.firstFrame, 15);  // floor(2·31/4)
  EXPECT_EQ(opt.lastFrame, 22);   // floor(3·31/4) − 1
  RunOptions empty = parsed("0/41");
  EXPECT_FALSE(applyShard(empty, 31));
  RunOptions none;
  EXPECT_TRUE(applyShard(none, 31));
  EXPECT_FALSE(none.partial);
}

TEST(Shard, ExplicitIndexAndCount) {
  gEnv.clear();
  const RunOptions o = parsed("3/8");
  EXPECT_EQ(o.shardIndex, 3);
  EXPECT_EQ(o.shardCount, 8);
  EXPECT_CONTAINS(refusal("8/8"), "shard index 8 is not below the shard count 8");
  EXPECT_CONTAINS(refusal("3"), "expected I/N");
  EXPECT_CONTAINS(refusal("-1/4"), "shard index I >= 0");
  EXPECT_CONTAINS(refusal("1/0"), "expected a shard count N");
  EXPECT_CONTAINS(refusal("1/x"), "expected a shard count N");
  EXPECT_CONTAINS(refusal("1/4/2"), "expected a shard count N");
}

// --array=0-6:2 runs ids 0, 2, 4, 6: shards 0..3 of 4; --array=1-4 runs ids 1..4: shards 0..3.
TEST(Shard, SlurmSteppedAndOneBasedArrays) {
  for (int id : {0, 2, 4, 6}) {
    slurmArray(id, 0, 6, 2, 4);
    const RunOptions o = parsed("slurm");
    EXPECT_EQ(o.shardIndex, id / 2);
    EXPECT_EQ(o.shardCount, 4);
    EXPECT_CONTAINS(o.shardOrigin, "SLURM_ARRAY_TASK_ID=" + std::to_string(id) + " _MIN=0");
  }
  for (int id = 1; id <= 4; ++id) {
    slurmArray(id, 1, 4, 1, 4);
    EXPECT_EQ(parsed("slurm").shardIndex, id - 1);
  }
  // Without _STEP and _COUNT (older Slurm): step 1, count from _MIN and _MAX.
  gEnv = {
      {"SLURM_ARRAY_TASK_ID", "5"}, {"SLURM_ARRAY_TASK_MIN", "3"}, {"SLURM_ARRAY_TASK_MAX", "9"}};
  EXPECT_EQ(parsed("slurm").shardIndex, 2);
  EXPECT_EQ(parsed("slurm").shardCount, 7);
}

TEST(Shard, SlurmArraysThatAreNotARangeAreRefused) {
  slurmArray(3, 1, 8, 1, 3);  // --array=1,3,8
  EXPECT_CONTAINS(refusal("slurm"), "not the whole range MIN-MAX:STEP");
  EXPECT_CONTAINS(refusal("slurm"), "--shard slurm/N");
  slurmArray(5, 5, 5, 1, 1);  // --array=5: a re-submitted task
  EXPECT_CONTAINS(refusal("slurm"), "would draw every frame as shard 0 of 1");
  EXPECT_CONTAINS(refusal("slurm"), "--shard 5/N");
  slurmArray(0, 0, 0, 1, 1);  // --array=0: one shard, every frame
  EXPECT_EQ(parsed("slurm").shardCount, 1);
  slurmArray(3, 0, 6, 2, 4);  // id 3 is not in 0-6:2
  EXPECT_CONTAINS(refusal("slurm"), "the task id is not in the array");
  gEnv.clear();
  EXPECT_CONTAINS(refusal("slurm"), "SLURM_ARRAY_TASK_ID is not set");
  gEnv = {{"SLURM_ARRAY_TASK_ID", "two"}};
  EXPECT_CONTAINS(refusal("slurm/4"), "SLURM_ARRAY_TASK_ID=\"two\" is not a whole number");
}

// slurm/N and k8s/N: the task id (completion index) is the shard index.
TEST(Shard, SlurmTaskIdAndKubernetesIndexWithACount) {
  slurmArray(5, 2, 5, 3, 2);  // --array=2,5 re-running shards 2 and 5 of 8
  RunOptions o = parsed("slurm/8");
  EXPECT_EQ(o.shardIndex, 5);
  EXPECT_EQ(o.shardCount, 8);
  EXPECT_CONTAINS(refusal("slurm/5"), "shard index 5 is not below the shard count 5");
  gEnv = {{"JOB_COMPLETION_INDEX", "6"}};
  o = parsed("k8s/7");
  EXPECT_EQ(o.shardIndex, 6);
  EXPECT_EQ(o.shardOrigin, "JOB_COMPLETION_INDEX=6");
  EXPECT_CONTAINS(refusal("k8s/6"), "(JOB_COMPLETION_INDEX=6)");
  gEnv.clear();
  EXPECT_CONTAINS(refusal("k8s/7"), "JOB_COMPLETION_INDEX is not set");
}
