// Checkpoints every N seconds (SetCheckpointSeconds, the pipeline's --checkpoint-minutes): they
// are written whatever the step, they do not change the result, and a run killed after one
// resumes from it to the same parameters as an uninterrupted run.
#include <gtest/gtest.h>

#include <filesystem>

#include "core/model/checkpoint.h"
#include "core/train/trainer.h"
#include "tests/core/train/trainer_testing.h"
#include "tests/testing.h"

namespace plantnerf::train {
namespace {
namespace fs = std::filesystem;

// 12 steps, step checkpoints off (only the final one), held-out images not rendered at the end.
Json Config() {
  return FastConfig(Scene(), {{"iterations", 12}, {"checkpoint_interval", 0}, {"heldout_image_eval", false}});
}

TEST(CheckpointSeconds, WrittenByTimeWithoutChangingTheResult) {
  testing::TempDir dir;
  Trainer timed(Config(), &Scene());
  timed.SetCheckpointPath(dir / "timed.bin");
  timed.SetCheckpointSeconds(1e-9);  // due after every step
  std::vector<int64_t> steps;
  timed.SetCheckpointCallback([&](const CheckpointInfo& info) { steps.push_back(info.step); });
  timed.Run();
  ASSERT_GE(steps.size(), 12u);
  EXPECT_EQ(steps.front(), 1);
  EXPECT_EQ(steps[6], 7);  // not a multiple of any interval

  Trainer plain(Config(), &Scene());
  plain.SetCheckpointPath(dir / "plain.bin");
  int plain_checkpoints = 0;
  plain.SetCheckpointCallback([&](const CheckpointInfo&) { ++plain_checkpoints; });
  plain.Run();
  EXPECT_EQ(plain_checkpoints, 1);  // the final one only
  EXPECT_TRUE(Params(timed) == Params(plain));
}

TEST(CheckpointSeconds, AKilledRunResumesFromTheLastTimedCheckpointBitExactly) {
  testing::TempDir dir;
  const fs::path ckpt = dir / "checkpoint.bin";
  {
    // The run "dies" right after the checkpoint of step 7: nothing after it reaches the disk.
    Trainer first(Config(), &Scene());
    first.SetCheckpointPath(ckpt);
    first.SetCheckpointSeconds(1e-9);
    first.SetCheckpointCallback([&](const CheckpointInfo& info) {
      if (info.step == 7) fs::copy_file(ckpt, dir / "at7.bin");
    });
    first.Run();
  }
  Trainer resumed(Config(), &Scene());
  resumed.LoadCheckpoint(dir / "at7.bin");
  EXPECT_EQ(resumed.step(), 7);
  resumed.Run();
  Trainer fresh(Config(), &Scene());
  fresh.Run();
  EXPECT_EQ(resumed.step(), 12);
  EXPECT_TRUE(Params(resumed) == Params(fresh));
}

}  // namespace
}  // namespace plantnerf::train
