// Resuming with another total (`--iters` changed between the start and the resume): from the
// checkpoint's step on, the run follows the schedules of a run planned for the new total, except
// that the frequency annealing never goes back; it ends close to an uninterrupted run of the new
// total; a second resume to the same total is bit-exact; a total below the step is refused.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <iostream>

#include "core/train/trainer.h"
#include "core/util/check.h"
#include "tests/core/train/trainer_testing.h"
#include "tests/testing.h"

namespace plantnerf::train {
namespace {

namespace fs = std::filesystem;

// Trains a run planned for `config`'s iterations up to `stop_at` and writes its checkpoint.
void TrainAndStopAt(const Json& config, int64_t stop_at, const fs::path& checkpoint) {
  Json c = config;
  c["training"]["checkpoint_interval"] = stop_at;
  Trainer first(c, &Scene());
  first.SetCheckpointPath(checkpoint);
  first.SetCheckpointCallback([&](const CheckpointInfo& info) {
    if (info.step == stop_at) first.RequestStop();
  });
  first.Run();
  THROW_CHECK_EQ(first.step(), stop_at);
}

// The old behaviour (no re-plan): the checkpoint claims it was planned for `iterations`.
void PretendPlannedFor(const fs::path& checkpoint, int64_t iterations) {
  Checkpoint c = ReadCheckpoint(checkpoint);
  c.config["training"]["iterations"] = iterations;
  WriteCheckpoint(checkpoint, c);
}

struct Outcome {
  double heldout_psnr = 0, occupied_fraction = 0;
};

Outcome Resume(const Json& config, const fs::path& checkpoint) {
  Trainer t(config, &Scene());
  t.LoadCheckpoint(checkpoint);
  const TrainSummary s = t.Run();
  return {s.heldout_psnr, s.occupied_fraction};
}

Outcome Uninterrupted(const Json& config) {
  Trainer t(config, &Scene());
  const TrainSummary s = t.Run();
  return {s.heldout_psnr, s.occupied_fraction};
}

// Runs a trainer resumed from `checkpoint` with `config` until `stop_at` (a checkpoint step).
std::vector<std::vector<float>> ResumeUntil(const Json& config, const fs::path& checkpoint,
                                            int64_t stop_at) {
  Json c = config;
  c["training"]["checkpoint_interval"] = 10;
  Trainer t(c, &Scene());
  t.LoadCheckpoint(checkpoint);
  t.SetCheckpointPath(checkpoint);
  t.SetCheckpointCallback([&](const CheckpointInfo& info) {
    if (info.step == stop_at) t.RequestStop();
  });
  t.Run();
  THROW_CHECK_EQ(t.step(), stop_at);
  return Params(t);
}

// A finished 40-step run resumed to 300 (the issue: --iters changed between start and resume).
TEST(Resume, ToALargerTotalFollowsItsScheduleButNeverUnanneals) {
  testing::TempDir dir;
  const fs::path ckpt = dir / "checkpoint.bin";
  TrainAndStopAt(FastConfig(Scene(), {{"iterations", 40}}), 40, ckpt);
  const Json config = FastConfig(Scene(), {{"iterations", 300}});
  Trainer resumed(config, &Scene()), fresh(config, &Scene());
  resumed.LoadCheckpoint(ckpt);
  EXPECT_EQ(resumed.options().iterations, 300);
  // The learning rate is the 300-step run's at every step from the checkpoint on.
  for (int64_t s : {40, 100, 200, 299}) EXPECT_EQ(resumed.LearningRateAt(s), fresh.LearningRateAt(s)) << s;
  // The 300-step plan anneals until step 60 (40/60 of the levels at step 40); the checkpoint had
  // every level on, and they stay on (the old behaviour switched the finest levels off again).
  EXPECT_LT(fresh.AnnealingProgressAt(40), 0.7);
  for (int64_t s : {40, 50, 60, 299}) EXPECT_EQ(resumed.AnnealingProgressAt(s), 1.0) << s;
  EXPECT_EQ(resumed.config().value("annealing_floor", 0.0), 1.0);
  // It ends like an uninterrupted run of 300 (sphere scene: the two within 1 dB).
  const TrainSummary r = resumed.Run(), u = fresh.Run();
  std::cout << "resumed 40→300: held-out " << r.heldout_psnr << " dB, occupancy "
            << r.occupied_fraction << "; uninterrupted 300: " << u.heldout_psnr << " dB, "
            << u.occupied_fraction << "\n";
  EXPECT_EQ(r.start_iteration, 40);
  EXPECT_EQ(r.iterations, 300);
  EXPECT_NEAR(r.heldout_psnr, u.heldout_psnr, 1.0);
  EXPECT_GT(r.occupied_fraction, 0.5 * u.occupied_fraction);
  EXPECT_LT(r.occupied_fraction, 2.0 * u.occupied_fraction);
}

// Step 100 of a run planned for 600, resumed to 200: no worse than an uninterrupted 200.
TEST(Resume, ToASmallerTotalEndsLikeARunOfThatTotal) {
  testing::TempDir dir;
  const fs::path ckpt = dir / "checkpoint.bin";
  TrainAndStopAt(FastConfig(Scene(), {{"iterations", 600}}), 100, ckpt);
  const Json config = FastConfig(Scene(), {{"iterations", 200}});
  Trainer resumed(config, &Scene()), fresh(config, &Scene());
  resumed.LoadCheckpoint(ckpt);
  EXPECT_EQ(resumed.LearningRateAt(100), fresh.LearningRateAt(100));
  EXPECT_EQ(resumed.LearningRateAt(199), fresh.LearningRateAt(199));
  EXPECT_EQ(resumed.AnnealingProgressAt(100), 1.0);
  const TrainSummary r = resumed.Run(), u = fresh.Run();
  std::cout << "resumed 600@100→200: held-out " << r.heldout_psnr << " dB, occupancy "
            << r.occupied_fraction << "; uninterrupted 200: " << u.heldout_psnr << " dB, "
            << u.occupied_fraction << "\n";
  EXPECT_EQ(r.iterations, 200);
  EXPECT_GT(r.heldout_psnr, u.heldout_psnr - 1.0);
  EXPECT_GT(r.occupied_fraction, 0.5 * u.occupied_fraction);
  EXPECT_LT(r.occupied_fraction, 2.0 * u.occupied_fraction);
}

// 30 → 400 resumed once to step 60, or interrupted at 50 and resumed again to 400: the same bits
// (the annealing floor travels in the checkpoint; at step 50 the 400-step plan alone says 0.6).
TEST(Resume, ResumingAgainToTheSameNewTotalIsBitExact) {
  testing::TempDir dir;
  const fs::path a = dir / "a.bin", b = dir / "b.bin";
  TrainAndStopAt(FastConfig(Scene(), {{"iterations", 30}}), 30, a);
  fs::copy_file(a, b);
  const Json config = FastConfig(Scene(), {{"iterations", 400}});
  const auto once = ResumeUntil(config, a, 60);
  ResumeUntil(config, b, 50);
  EXPECT_EQ(ReadCheckpoint(b).config.value("annealing_floor", 0.0), 1.0);
  const auto twice = ResumeUntil(config, b, 60);
  EXPECT_TRUE(once == twice);
}

TEST(Resume, ToFewerStepsThanTheCheckpointHasIsRefused) {
  testing::TempDir dir;
  const fs::path ckpt = dir / "checkpoint.bin";
  TrainAndStopAt(FastConfig(Scene(), {{"iterations", 40}}), 40, ckpt);
  Trainer t(FastConfig(Scene(), {{"iterations", 30}}), &Scene());
  try {
    t.LoadCheckpoint(ckpt);
    FAIL() << "no error";
  } catch (const UserError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(ckpt.string()), std::string::npos) << what;
    EXPECT_NE(what.find("done 40 steps of a run of 40"), std::string::npos) << what;
    EXPECT_NE(what.find("30"), std::string::npos) << what;
    EXPECT_NE(what.find("iterations ≥ 40"), std::string::npos) << what;
  }
  // The same total resumes (nothing left to do) and records no annealing floor.
  Trainer same(FastConfig(Scene(), {{"iterations", 40}}), &Scene());
  same.LoadCheckpoint(ckpt);
  EXPECT_FALSE(same.config().contains("annealing_floor"));
  EXPECT_EQ(same.Run().iterations, 40);
}

int64_t EnvInt(const char* name, int64_t fallback) {
  const char* v = std::getenv(name);
  return v ? std::atoll(v) : fallback;
}

// Exploration (not run by default): T1 K T2 [MSE] in the environment; OLD=1 emulates the code before
// the annealing floor (the checkpoint claims it was planned for T2: no floor).
TEST(Resume, DISABLED_Explore) {
  const int64_t t1 = EnvInt("T1", 300), k = EnvInt("K", 150), t2 = EnvInt("T2", 600);
  testing::TempDir dir;
  const fs::path ckpt = dir / "checkpoint.bin";
  const int64_t mse = EnvInt("MSE", 100);  // MSE warm-up steps (the test config's 100)
  TrainAndStopAt(FastConfig(Scene(), {{"iterations", t1}, {"mse_warmup_steps", mse}}), k, ckpt);
  if (EnvInt("OLD", 0)) PretendPlannedFor(ckpt, t2);
  const Json config2 = FastConfig(Scene(), {{"iterations", t2}, {"mse_warmup_steps", mse}});
  const Outcome r = Resume(config2, ckpt), u = Uninterrupted(config2);
  std::cout << "T1 " << t1 << " K " << k << " T2 " << t2 << " old " << EnvInt("OLD", 0)
            << ": resumed PSNR " << r.heldout_psnr << " occ " << r.occupied_fraction
            << " | uninterrupted PSNR " << u.heldout_psnr << " occ " << u.occupied_fraction << "\n";
}

}  // namespace
}  // namespace plantnerf::train
