// StageRunner: child output reaches the log, the exit code is reported, Cancel stops a child;
// ReadTrainingCurve parses the trainer's CSV.
#include "ui/stage_runner.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

#include "core/util/file.h"
#include "tests/testing.h"

namespace plantnerf::ui {
namespace {

bool Contains(const std::vector<std::string>& lines, const std::string& text) {
  for (const auto& l : lines) {
    if (l.find(text) != std::string::npos) return true;
  }
  return false;
}

TEST(StageRunner, OutputGoesToTheLogAndExitCodeIsKept) {
  LogBuffer log;
  StageRunner runner(&log);
  ASSERT_TRUE(runner.Start("demo", "echo hello-from-stage; echo oops >&2; exit 3"));
  runner.Wait();
  EXPECT_FALSE(runner.running());
  EXPECT_EQ(runner.exit_code(), 3);
  const auto lines = log.Lines();
  EXPECT_TRUE(Contains(lines, "hello-from-stage"));
  EXPECT_TRUE(Contains(lines, "oops"));
  EXPECT_TRUE(Contains(lines, "exit code 3"));
}

TEST(StageRunner, CancelStopsTheChild) {
  LogBuffer log;
  StageRunner runner(&log);
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(runner.Start("sleep", "exec sleep 30"));
  EXPECT_TRUE(runner.running());
  EXPECT_FALSE(runner.Start("second", "true"));  // one at a time
  runner.Cancel();
  runner.Wait();
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 10.0);
  EXPECT_EQ(runner.exit_code(), 128 + 15);
}

TEST(TrainingCurve, ParsesTrainerCsvAndSkipsBadRows) {
  plantnerf::testing::TempDir dir;
  WriteFileAtomic(dir / "train_log.csv",
                  "step,elapsed_s,loss,train_psnr,heldout_psnr,learning_rate\n"
                  "50,1.0,0.12,9.5,nan,0.01\n"
                  "garbage\n"
                  "100,2.0,0.08,12.25,11.5,0.01\n");
  const TrainingCurve c = ReadTrainingCurve(dir / "train_log.csv");
  ASSERT_EQ(c.step.size(), 2u);
  EXPECT_EQ(c.step[1], 100.0f);
  EXPECT_FLOAT_EQ(c.loss[0], 0.12f);
  EXPECT_FLOAT_EQ(c.train_psnr[1], 12.25f);
  EXPECT_TRUE(std::isnan(c.heldout_psnr[0]));
  EXPECT_TRUE(ReadTrainingCurve(dir / "missing.csv").step.empty());
}

}  // namespace
}  // namespace plantnerf::ui
