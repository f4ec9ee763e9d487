// The viewer's in-process training of a project trains it the way `plantnerf train` did: the
// recorded options (background above all) are read back, a run from the viewer is about as fast
// as the train stage on the same project (a regression test of the live run being 12× slower:
// the white-background plant trained on the preset's black background), a resumed run keeps the
// quality of the model it resumed, and the final held-out SSIM is computed (as in the CLI).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>

#include "core/pipeline/record_file.h"
#include "core/pipeline/runner.h"
#include "core/pipeline/train_stage.h"
#include "core/util/check.h"
#include "core/util/file.h"
#include "tests/ui/sphere_project.h"
#include "ui/live_training.h"
#include "ui/project_training.h"

namespace plantnerf::ui {
namespace {

namespace fs = std::filesystem;

fs::path TempProject(const std::string& name) {
  return fs::temp_directory_path() / ("plantnerf_live_project_" + name);
}

// What `plantnerf run` records for the train stage.
void RecordTrainStage(const fs::path& project, const pipeline::TrainStageOptions& o) {
  pipeline::RecordFile record(pipeline::ProjectRecordPath(project));
  record.SetStage("train", Json{{"status", "done"}, {"options", o.ToJson()}});
  record.Save();
}

TEST(RecordedTrainStageOptions, ReadsProjectJsonThenModelConfigElseDefaults) {
  const fs::path project = TempProject("recorded");
  fs::remove_all(project);
  fs::create_directories(project / "model");
  std::string source = "x";
  pipeline::TrainStageOptions none = RecordedTrainStageOptions(project, &source);
  EXPECT_TRUE(source.empty());
  EXPECT_TRUE(none.background.empty());
  EXPECT_EQ(none.preset, "fast");

  // model/config.json (a `plantnerf train --background 1,1,1 --downscale 2` run).
  WriteJsonFile(project / "model" / "config.json",
                Json{{"training", {{"preset", "balanced"}, {"background", {1.0, 1.0, 1.0}}}},
                     {"data", {{"downscale", 2}, {"holdout_every", 5}, {"max_frames", 0}}}});
  pipeline::TrainStageOptions from_config = RecordedTrainStageOptions(project, &source);
  EXPECT_NE(source.find("config.json"), std::string::npos) << source;
  EXPECT_EQ(from_config.preset, "balanced");
  EXPECT_EQ(from_config.background, (std::vector<double>{1.0, 1.0, 1.0}));
  EXPECT_EQ(from_config.downscale, 2);
  EXPECT_EQ(from_config.holdout_every, 5);

  // project.json wins, with every override the user gave.
  pipeline::TrainStageOptions o;
  o.preset = "fast";
  o.background = {0.5, 0.5, 0.5};
  o.batch_rays = 1024;
  o.learning_rate = 0.005;
  o.seed = 7;
  o.iterations = 123;  // not taken: the live run sets its own
  o.holdout_every = 4;
  RecordTrainStage(project, o);
  pipeline::TrainStageOptions from_record = RecordedTrainStageOptions(project, &source);
  EXPECT_NE(source.find("project.json"), std::string::npos) << source;
  EXPECT_EQ(from_record.background, o.background);
  EXPECT_EQ(from_record.batch_rays, 1024);
  EXPECT_DOUBLE_EQ(from_record.learning_rate, 0.005);
  EXPECT_EQ(from_record.seed, 7);
  EXPECT_EQ(from_record.holdout_every, 4);
  EXPECT_EQ(from_record.iterations, 0);
  // The stages panel's Train button passes them to `plantnerf train`.
  EXPECT_EQ(TrainDataFlags(from_record), " --background 0.5,0.5,0.5 --holdout-every 4");
  EXPECT_EQ(TrainDataFlags(pipeline::TrainStageOptions()), "");

  // The live options override it; another preset drops that preset's learning rate and batch.
  LiveTrainingOptions live;
  live.iterations = 50;
  live.time_budget_s = 9;
  EXPECT_EQ(LiveStageOptions(project, live).batch_rays, 1024);
  live.preset = "balanced";
  live.background = {0.0, 0.0, 0.0};
  const pipeline::TrainStageOptions s = LiveStageOptions(project, live);
  EXPECT_EQ(s.preset, "balanced");
  EXPECT_EQ(s.batch_rays, 0);
  EXPECT_EQ(s.learning_rate, 0.0);
  EXPECT_EQ(s.background, live.background);
  EXPECT_EQ(s.iterations, 50);
  EXPECT_EQ(s.time_budget_s, 9);
  EXPECT_EQ(s.holdout_every, 4);

  // A broken record is an error naming the file, not a silent default.
  WriteFileAtomic(pipeline::ProjectRecordPath(project),
                  R"({"stages": {"train": {"options": {"overrides": {"background": "white"}}}}})");
  try {
    RecordedTrainStageOptions(project);
    FAIL() << "expected a UserError";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("project.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("background"), std::string::npos) << e.what();
  }
  fs::remove_all(project);
}

// One trainer thread each, the same project and iterations: the train stage (as the CLI runs it)
// and the viewer's live run (snapshots every 10 steps for the preview, as in the viewer).
TEST(LiveTrainingOfAProject, TrainsAsFastAsTheTrainStageAndResumesWithoutLoss) {
  const fs::path project = TempProject("train");
  const fs::path preset = testing::WriteSphereProject(project, 10, 32);
  pipeline::TrainStageOptions cli;
  cli.preset = preset.string();
  cli.iterations = 240;
  cli.batch_rays = 512;
  cli.background = {1.0, 1.0, 1.0};  // the frames' background, as `plantnerf run` is told
  cli.holdout_every = 5;
  RecordTrainStage(project, cli);
  pipeline::StageContext context;
  context.num_threads = 1;
  const pipeline::TrainStageSummary direct = pipeline::RunTrainStage(project, cli, context);
  ASSERT_GT(direct.train.iterations_per_second, 0);
  ASSERT_TRUE(std::isfinite(direct.train.heldout_psnr));

  LiveTraining live;
  LiveTrainingOptions o;
  o.threads = 1;
  o.nice = 0;
  o.iterations = cli.iterations;
  o.write_outputs = false;
  o.final_image_eval = true;
  std::string error;
  ASSERT_TRUE(live.Start(project, o, &error)) << error;
  live.Wait();
  const LiveTrainingStats fresh = live.Stats();
  ASSERT_EQ(fresh.step, cli.iterations) << fresh.message;
  EXPECT_GE(fresh.run_iterations_per_second, 0.5 * direct.train.iterations_per_second)
      << "live " << fresh.run_iterations_per_second << " it/s, train stage "
      << direct.train.iterations_per_second << " it/s";
  EXPECT_GT(fresh.summary.heldout_psnr, direct.train.heldout_psnr - 1.5)
      << "live " << fresh.summary.heldout_psnr << " dB, train stage "
      << direct.train.heldout_psnr << " dB";
  EXPECT_TRUE(std::isfinite(fresh.summary.heldout_ssim)) << "no SSIM function set";
  EXPECT_GT(fresh.summary.heldout_ssim, 0.3);

  // Resume the train stage's checkpoint in-process: the model must not get worse.
  o.resume = true;
  o.write_outputs = true;
  o.final_image_eval = false;
  o.iterations = cli.iterations + 40;
  ASSERT_TRUE(live.Start(project, o, &error)) << error;
  live.Wait();
  const LiveTrainingStats resumed = live.Stats();
  EXPECT_EQ(resumed.summary.start_iteration, cli.iterations) << resumed.message;
  EXPECT_EQ(resumed.step, cli.iterations + 40);
  EXPECT_GT(resumed.summary.heldout_psnr, direct.train.heldout_psnr - 0.5)
      << "resumed " << resumed.summary.heldout_psnr << " dB, before "
      << direct.train.heldout_psnr << " dB";
  // The training log kept the rows before the resume.
  const std::string log = ReadFileToString(project / "model" / "train_log.csv");
  EXPECT_NE(log.find("\n50,"), std::string::npos) << log.substr(0, 200);
  fs::remove_all(project);
}

}  // namespace
}  // namespace plantnerf::ui
