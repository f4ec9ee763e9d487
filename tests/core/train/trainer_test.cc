#include "core/train/trainer.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <cmath>
#include <cstdio>

#include "core/train/presets.h"
#include "core/util/check.h"
#include "core/util/file.h"
#include "core/util/logging.h"
#include "tests/core/train/synthetic_scene.h"
#include "tests/core/train/trainer_testing.h"
#include "tests/testing.h"

namespace plantnerf::train {
namespace {

TEST(Trainer, PresetsResolveAndBuild) {
  for (const std::string name : {"fast", "balanced", "paper"}) {
    const Json preset = LoadPreset(name);
    const Json config = ResolveRunConfig(preset, Json{{"iterations", 10}}, Scene());
    Trainer trainer(config, &Scene());
    EXPECT_GT(trainer.field().NumParameters(), 0) << name;
    EXPECT_EQ(trainer.coarse_field() != nullptr, name == "paper") << name;
  }
  const Json paper = LoadPreset("paper");
  EXPECT_EQ(paper["training"]["learning_rate"], 0.0005);
  EXPECT_EQ(paper["training"]["batch_rays"], 4096);
  EXPECT_EQ(paper["sampling"]["coarse_samples"], 64);
  EXPECT_EQ(paper["sampling"]["fine_samples"], 128);
  EXPECT_EQ(paper["field"]["trunk"]["n_hidden_layers"], 8);
  EXPECT_EQ(paper["field"]["trunk"]["n_neurons"], 256);
  EXPECT_EQ(LoadPreset("balanced")["preset_chain"], Json({"balanced", "fast"}));
}

TEST(Trainer, CapacityRuleFollowsResolution) {
  const model::TrainingData small = model::TrainingData::FromImages(scene::MakeSphereViews(2, 32), scene::SphereBounds(), {});
  const model::TrainingData large = model::TrainingData::FromImages(scene::MakeSphereViews(2, 256), scene::SphereBounds(), {});
  const Json f = LoadPreset("fast")["field"];
  const Json a = ApplyCapacityRule(f, small), b = ApplyCapacityRule(f, large);
  EXPECT_LT(a["encoding"]["max_resolution"].get<int>(), b["encoding"]["max_resolution"].get<int>());
  EXPECT_LE(a["encoding"]["log2_hashmap_size"].get<int>(), b["encoding"]["log2_hashmap_size"].get<int>());
  EXPECT_GE(a["encoding"]["log2_hashmap_size"].get<int>(), 15);
  EXPECT_LE(b["encoding"]["log2_hashmap_size"].get<int>(), 20);
}

TEST(Trainer, OverfitsATinySceneAbove30Db) {
  const auto t0 = std::chrono::steady_clock::now();
  Trainer trainer(FastConfig(Scene(), {{"iterations", 300}}), &Scene());
  const TrainSummary s = trainer.Run();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << s.BriefReport() << " (" << seconds << " s)\n";
  EXPECT_EQ(s.termination, Termination::kIterations);
  EXPECT_GT(s.final_train_psnr, 30.0);
  EXPECT_GT(s.heldout_psnr, 15.0);
  EXPECT_GT(s.occupied_fraction, 0.0);
  EXPECT_LT(s.occupied_fraction, 0.9);  // the grid pruned empty space
}

TEST(Trainer, ResumeFromCheckpointIsBitExact) {
  testing::TempDir dir;
  const Json config = FastConfig(Scene(), {{"iterations", 60}, {"checkpoint_interval", 30},
                                           {"snapshot_interval", 20}});
  Trainer full(config, &Scene());
  full.Run();
  // Interrupted: stop at 30 (a checkpoint), then a fresh trainer resumes from the file.
  {
    Trainer first(config, &Scene());
    first.SetCheckpointPath(dir / "checkpoint.bin");
    first.SetCheckpointCallback([&](const CheckpointInfo& info) {
      if (info.step == 30) first.RequestStop();
    });
    const TrainSummary s = first.Run();
    EXPECT_EQ(s.termination, Termination::kUserStop);
    EXPECT_EQ(s.iterations, 30);
  }
  Trainer resumed(config, &Scene());
  resumed.LoadCheckpoint(dir / "checkpoint.bin");
  EXPECT_EQ(resumed.step(), 30);
  const TrainSummary s = resumed.Run();
  EXPECT_EQ(s.start_iteration, 30);
  EXPECT_EQ(s.iterations, 60);
  EXPECT_TRUE(Params(resumed) == Params(full));  // bit for bit
  EXPECT_EQ(resumed.occupancy_grid().density_ema(), full.occupancy_grid().density_ema());
  EXPECT_EQ(resumed.MakeCheckpoint().adam_m, full.MakeCheckpoint().adam_m);
}

TEST(Trainer, SameSeedAndThreadsGiveTheSameResultAnotherSeedDoesNot) {
  const Json config = FastConfig(Scene(), {{"iterations", 20}});
  Trainer a(config, &Scene()), b(config, &Scene());
  a.Run();
  b.Run();
  EXPECT_TRUE(Params(a) == Params(b));
  Trainer c(FastConfig(Scene(), {{"iterations", 20}, {"seed", 12345}}), &Scene());
  c.Run();
  EXPECT_FALSE(Params(a) == Params(c));
}

TEST(Trainer, CheckpointRoundTripAndCorruptFiles) {
  testing::TempDir dir;
  Trainer t(FastConfig(Scene(), {{"iterations", 5}}), &Scene());
  t.SetCheckpointPath(dir / "model/checkpoint.bin");
  t.SetLogPath(dir / "model/train_log.csv");
  t.Run();
  const model::Checkpoint c = model::ReadCheckpoint(dir / "model/checkpoint.bin");
  EXPECT_EQ(c.step, 5);
  EXPECT_EQ(c.config["field"], t.config()["field"]);
  const model::LoadedModel model = model::ModelFromCheckpoint(c);
  std::vector<std::vector<float>> loaded;
  for (ParameterBlock* b : model.field->Parameters()) loaded.push_back(b->values);
  EXPECT_TRUE(loaded == Params(t));
  EXPECT_NE(ReadFileToString(dir / "model/train_log.csv").find("step,elapsed_s"), std::string::npos);
  // Truncated, flipped and foreign files are UserErrors.
  std::string bytes = ReadFileToString(dir / "model/checkpoint.bin");
  WriteFileAtomic(dir / "truncated.bin", bytes.substr(0, bytes.size() / 2));
  EXPECT_THROW(model::ReadCheckpoint(dir / "truncated.bin"), UserError);
  bytes[bytes.size() / 2] ^= 0x5a;
  WriteFileAtomic(dir / "flipped.bin", bytes);
  EXPECT_THROW(model::ReadCheckpoint(dir / "flipped.bin"), UserError);
  WriteFileAtomic(dir / "foreign.bin", "hello");
  EXPECT_THROW(model::ReadCheckpoint(dir / "foreign.bin"), UserError);
  EXPECT_THROW(model::ReadCheckpoint(dir / "missing.bin"), UserError);
  // A checkpoint of another config does not load.
  Trainer other(FastConfig(Scene(), {{"iterations", 5}, {"auto_capacity", false}}), &Scene());
  EXPECT_THROW(other.LoadCheckpoint(dir / "model/checkpoint.bin"), UserError);
}

TEST(Trainer, AllBlackImagesTrainToBlackAndSaySo) {
  const model::TrainingData black =
      model::TrainingData::FromImages(scene::MakeSphereViews(4, 16, true), scene::SphereBounds(), {});
  Trainer t(FastConfig(black, {{"iterations", 60}}), &black);
  const TrainSummary s = t.Run();
  EXPECT_EQ(s.termination, Termination::kIterations);
  EXPECT_GT(s.final_train_psnr, 30.0);
  EXPECT_NE(s.message.find("black"), std::string::npos) << s.message;
}

TEST(Trainer, SingleViewTrainsWithoutHeldOutPsnr) {
  const model::TrainingData one =
      model::TrainingData::FromImages(scene::MakeSphereViews(1, 16), scene::SphereBounds(), {});
  Trainer t(FastConfig(one, {{"iterations", 40}, {"eval_interval", 10}}), &one);
  const TrainSummary s = t.Run();
  EXPECT_EQ(s.termination, Termination::kIterations);
  EXPECT_TRUE(std::isnan(s.heldout_psnr));
  EXPECT_NE(s.message.find("one view"), std::string::npos) << s.message;
  EXPECT_NE(s.BriefReport().find("no held-out views"), std::string::npos);
}

TEST(Trainer, RaysThatMissTheBoxSeeTheBackground) {
  // A box around the central sphere only: rays past it have no samples and get the background.
  const AlignedBox small(Eigen::Vector3d::Constant(-0.2), Eigen::Vector3d::Constant(0.2));
  model::TrainingDataOptions o;
  o.bounds_margin = 0.0;
  const model::TrainingData data = model::TrainingData::FromImages(scene::MakeSphereViews(4, 16), small, o);
  EXPECT_LT(data.TrainRayHitFraction(), 0.5);
  Trainer t(FastConfig(data, {{"iterations", 30}}), &data);
  const TrainSummary s = t.Run();
  EXPECT_EQ(s.termination, Termination::kIterations);
  EXPECT_TRUE(std::isfinite(s.final_train_psnr));
  EXPECT_NE(s.message.find("pass through the scene box"), std::string::npos) << s.message;
  // A render of a ray that misses is exactly the background.
  const float origin[3] = {10, 10, 10}, direction[3] = {1, 0, 0};
  model::RenderResult r;
  model::RenderRays(t.View(), origin, direction, 1, DropoutMode::Off(), &r);
  EXPECT_EQ(r.rgb[0], 0.0f);
  EXPECT_EQ(r.opacity[0], 0.0f);
}

TEST(Trainer, DivergingLearningRateRollsBackThenReportsDivergence) {
  std::vector<std::string> warnings;
  ScopedLogSink sink([&](LogLevel level, const std::string& m) {
    if (level >= LogLevel::kWarning) warnings.push_back(m);
  });
  Trainer t(FastConfig(Scene(), {{"iterations", 200}, {"learning_rate", 1e30},
                                 {"lr_warmup_steps", 0}, {"snapshot_interval", 5},
                                 {"max_rollbacks", 3}}),
            &Scene());
  const TrainSummary s = t.Run();
  EXPECT_EQ(s.termination, Termination::kDiverged) << s.BriefReport();
  EXPECT_EQ(s.rollbacks, 4);
  EXPECT_NE(s.message.find("diverged"), std::string::npos) << s.message;
  EXPECT_NE(s.message.find("rolled back"), std::string::npos) << s.message;
  EXPECT_GE(warnings.size(), 3u);
  for (ParameterBlock* b : t.field().Parameters()) {
    for (float x : b->values) ASSERT_TRUE(std::isfinite(x));  // the last good state
  }
}

TEST(Trainer, PauseResumeAndStopFromAnotherThread) {
  Trainer t(FastConfig(Scene(), {{"iterations", 100000}, {"log_interval", 1}}), &Scene());
  std::atomic<int64_t> seen{0};
  t.SetIterationCallback([&](const IterationInfo& info) { seen = info.step; });
  std::thread control([&] {
    while (seen < 3) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    t.Pause();
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    const int64_t at_pause = seen;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    EXPECT_LE(seen - at_pause, 1);  // at most the step in flight finished
    EXPECT_TRUE(t.IsPaused());
    t.Resume();
    while (seen < at_pause + 3) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    t.RequestStop();
  });
  const TrainSummary s = t.Run();
  control.join();
  EXPECT_EQ(s.termination, Termination::kUserStop);
  EXPECT_LT(s.iterations, 1000);
}

TEST(Trainer, TimeBudgetStopsTheRun) {
  Trainer t(FastConfig(Scene(), {{"iterations", 100000}, {"time_budget_s", 0.5}}), &Scene());
  const TrainSummary s = t.Run();
  EXPECT_EQ(s.termination, Termination::kTimeBudget);
  EXPECT_LT(s.seconds, 30.0);
}

TEST(Trainer, PaperPresetTakesHierarchicalSteps) {
  Json preset = LoadPreset("paper");
  const model::TrainingData tiny =
      model::TrainingData::FromImages(scene::MakeSphereViews(2, 8), scene::SphereBounds(), {});
  Trainer t(ResolveRunConfig(preset, Json{{"iterations", 3}, {"batch_rays", 64}, {"threads", 2}}, tiny), &tiny);
  const TrainSummary s = t.Run();
  EXPECT_EQ(s.termination, Termination::kIterations);
  EXPECT_EQ(s.iterations, 3);
  EXPECT_GT(s.samples_per_second, 0.0);
  EXPECT_TRUE(std::isfinite(s.final_train_psnr));
}

// Render chunks stay within the memory bound at every preset: the paper model (192 samples per
// ray, ~10 KB of activations per sample) gets a few hundred rays per chunk instead of 8192 (≈16
// GB of activations).
TEST(Trainer, RenderChunksAreBoundedByMemoryAtEveryPreset) {
  const model::TrainingData tiny =
      model::TrainingData::FromImages(scene::MakeSphereViews(2, 8), scene::SphereBounds(), {});
  for (const char* name : {"fast", "balanced", "paper"}) {
    Trainer t(ResolveRunConfig(LoadPreset(name), Json{{"iterations", 1}, {"threads", 1}}, tiny),
              &tiny);
    const model::ModelView view = t.View();
    const int64_t chunk = model::RenderChunkRays(view, 8192);
    const int64_t per_ray = view.sampling.Hierarchical()
                                ? view.sampling.coarse_samples + view.sampling.fine_samples
                                : view.sampling.march.max_samples_per_ray;
    EXPECT_GE(chunk, 1) << name;
    std::printf("%s: %lld rays per render chunk\n", name, static_cast<long long>(chunk));
    EXPECT_LE(chunk * per_ray * view.field->WorkspaceBytesPerSample(), model::kRenderChunkBytes) << name;
    if (view.sampling.Hierarchical()) {
      EXPECT_LT(chunk, 2048) << name;
      EXPECT_GT(view.field->WorkspaceBytesPerSample(), 8000) << name;  // the 8×256 MLP
    }
  }
}

}  // namespace
}  // namespace plantnerf::train
