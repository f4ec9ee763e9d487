// `plantnerf run` end to end on a tiny sphere scene (image folder + known poses): all eight stages,
// a rerun that redoes nothing, an option change that reruns that stage and the later ones,
// SIGINT and SIGKILL during training (exit 130 / killed; every file parses; the next run skips
// select and pose and continues training from the checkpoint), and clear errors for bad input.
#include <gtest/gtest.h>

#include <filesystem>

#include "core/model/checkpoint.h"
#include "core/util/json.h"
#include "tests/app/run_helpers.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {
namespace fs = std::filesystem;
using namespace testing::run;
using model::ReadCheckpoint;

class RunCli : public ::testing::Test {
 protected:
  void SetUp() override {
    MakeSphereDataset(dir_ / "scene");
    preset_ = WriteTinyPreset(dir_.path());
  }
  // `run` of the scene's image folder with its known poses into dir/plant.
  std::string Args(const std::string& extra) const {
    return fmt::format("run {} -o {} --preset {} --n 8 --poses-from {} {} {}",
                       (dir_ / "scene/images").string(), project().string(), preset_.string(),
                       (dir_ / "scene").string(), CheapStageFlags(), extra);
  }
  fs::path project() const { return dir_ / "plant"; }
  Json Record() const { return ReadJsonFile(project() / "project.json"); }
  std::string Finished(const std::string& stage) const {
    return Record()["stages"][stage].value("finished", "");
  }

  testing::TempDir dir_;
  fs::path preset_;
};

TEST_F(RunCli, AllStagesThenNothingRedoneThenOnlyWhatChanged) {
  auto r = testing::RunPlantnerf(Args("--iters 30"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f : {"frames/selection.json", "poses/transforms.json", "model/checkpoint.bin",
                        "model/train_summary.json", "maps/uncertainty.json", "maps/residuals.bin",
                        "mesh/plant.glb", "mesh/traits.json", "guidance.json", "guidance.png",
                        "report.html", "project.json", "masks/masks.json"}) {
    EXPECT_TRUE(fs::exists(project() / f)) << f;
  }
  EXPECT_NE(r.output.find("== time per stage"), std::string::npos) << r.output;
  Json record = Record();
  for (const std::string stage : {"select", "pose", "masks", "train", "uncertainty", "calibration",
                                  "mesh", "guide", "report"}) {
    EXPECT_EQ(record["stages"][stage]["status"], "done") << stage;
    EXPECT_EQ(record["stages"][stage]["options_hash"].get<std::string>().size(), 16u);
  }
  EXPECT_EQ(record["stages"]["select"]["summary"]["num_selected"], 8);
  EXPECT_EQ(record["stages"]["train"]["summary"]["iterations"], 30);
  // How whole the mesh is, and at what voxel size, in the scene's units.
  const Json traits = ReadJsonFile(project() / "mesh/traits.json");
  EXPECT_GT(traits.at("voxel_size").get<double>(), 0.0);
  EXPECT_EQ(traits.at("voxel_size"), traits.at("summary").at("voxel_size"));
  EXPECT_GE(traits.at("components").get<int>(), 0);
  const double largest = traits.at("largest_component_face_fraction").get<double>();
  EXPECT_TRUE(largest >= 0.0 && largest <= 1.0) << largest;
  EXPECT_TRUE(traits.contains("units"));
  const auto checkpoint_mtime = fs::last_write_time(project() / "model/checkpoint.bin");
  const auto report_mtime = fs::last_write_time(project() / "report.html");

  // Rerun: every stage skipped, nothing rewritten.
  r = testing::RunPlantnerf(Args("--iters 30"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(Count(r.output, "skipped (up to date)"), 2 * 9) << r.output;  // progress lines + table
  EXPECT_EQ(Count(r.output, ": running"), 0) << r.output;
  EXPECT_EQ(fs::last_write_time(project() / "model/checkpoint.bin"), checkpoint_mtime);
  EXPECT_EQ(fs::last_write_time(project() / "report.html"), report_mtime);
  EXPECT_EQ(Record()["stages"]["train"]["finished"], record["stages"]["train"]["finished"]);

  // A mesh option changed: mesh, guide and report rerun; the model is untouched.
  r = testing::RunPlantnerf(Args("--iters 30 --alpha 0.2"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("[5/9] uncertainty: skipped (up to date)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("[7/9] mesh: running (options changed)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("[8/9] guide: running (an earlier stage ran)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("[9/9] report: running"), std::string::npos) << r.output;
  EXPECT_EQ(fs::last_write_time(project() / "model/checkpoint.bin"), checkpoint_mtime);
  EXPECT_EQ(Record()["stages"]["mesh"]["options"]["alpha"], 0.2);

  // More iterations: train and everything after it rerun, select, pose and masks do not.
  const std::string select_finished = Finished("select");
  r = testing::RunPlantnerf(Args("--iters 40 --alpha 0.2"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("[4/9] train: running (options changed)"), std::string::npos) << r.output;
  EXPECT_EQ(Count(r.output, "skipped (up to date)"), 2 * 3) << r.output;
  EXPECT_EQ(Finished("select"), select_finished);
  EXPECT_EQ(ReadCheckpoint(project() / "model/checkpoint.bin").step, 40);
}

TEST_F(RunCli, SigintDuringTrainingThenResume) {
  const std::string args = Args("--iters 1000000 --time-budget 6s");
  testing::run::Child child(args, dir_ / "log1.txt");
  ASSERT_TRUE(WaitForFile(&child, project() / "model/checkpoint.bin")) << child.Log();
  child.Signal(SIGINT);
  ASSERT_EQ(child.Wait(), 130) << child.Log();
  EXPECT_NE(child.Log().find("interrupted"), std::string::npos) << child.Log();
  Json record = Record();
  EXPECT_EQ(record["stages"]["select"]["status"], "done");
  EXPECT_EQ(record["stages"]["pose"]["status"], "done");
  EXPECT_EQ(record["stages"]["train"]["status"], "interrupted");
  EXPECT_FALSE(record["stages"].contains("uncertainty"));
  const int64_t stopped_at = ReadCheckpoint(project() / "model/checkpoint.bin").step;
  EXPECT_GE(stopped_at, 10);
  const std::string select_finished = Finished("select");
  const auto frames_mtime = fs::last_write_time(project() / "frames/selection.json");

  const auto r = testing::RunPlantnerf(args);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("[1/9] select: skipped (up to date)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("[2/9] pose: skipped (up to date)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("[4/9] train: running (was interrupted)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("resuming from step"), std::string::npos) << r.output;
  const Json summary = ReadJsonFile(project() / "model/train_summary.json");
  EXPECT_EQ(summary["resumed"], true);
  EXPECT_EQ(summary["start_iteration"], stopped_at);
  EXPECT_GT(summary["iterations"].get<int64_t>(), stopped_at);
  EXPECT_EQ(Finished("select"), select_finished);
  EXPECT_EQ(fs::last_write_time(project() / "frames/selection.json"), frames_mtime);
  record = Record();
  for (const std::string stage : {"train", "uncertainty", "mesh", "guide", "report"}) {
    EXPECT_EQ(record["stages"][stage]["status"], "done") << stage;
  }
}

TEST_F(RunCli, SigkillDuringTrainingLeavesParsableFilesAndResumes) {
  const std::string args = Args("--iters 1000000 --time-budget 4s");
  {
    testing::run::Child child(args, dir_ / "log1.txt");
    ASSERT_TRUE(WaitForFile(&child, project() / "model/checkpoint.bin")) << child.Log();
    std::this_thread::sleep_for(std::chrono::milliseconds(150));  // mid-way through later steps
    child.Signal(SIGKILL);
    EXPECT_EQ(child.Wait(), 128 + SIGKILL);
  }
  // Every JSON file and the checkpoint parse.
  int json_files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(project())) {
    const std::string name = entry.path().filename().string();
    if (entry.is_regular_file() && entry.path().extension() == ".json" && name[0] != '.') {
      EXPECT_NO_THROW(ReadJsonFile(entry.path())) << entry.path();
      ++json_files;
    }
  }
  EXPECT_GE(json_files, 4);  // project, selection, transforms, config
  EXPECT_EQ(Record()["stages"]["train"]["status"], "interrupted");
  const int64_t killed_at = ReadCheckpoint(project() / "model/checkpoint.bin").step;
  EXPECT_GE(killed_at, 10);

  const auto r = testing::RunPlantnerf(args);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("[2/9] pose: skipped (up to date)"), std::string::npos) << r.output;
  const Json summary = ReadJsonFile(project() / "model/train_summary.json");
  EXPECT_EQ(summary["resumed"], true);
  EXPECT_EQ(summary["start_iteration"], killed_at);
  EXPECT_EQ(Record()["stages"]["report"]["status"], "done");
}

// --strategy reaches the select stage: uniform picks evenly spaced frames (first and last
// included), a change of strategy reruns select, and an unknown one is named before anything runs.
TEST_F(RunCli, StrategyFlagSelectsUniformFramesAndRerunsSelectWhenChanged) {
  const std::string base = fmt::format("run {} -o {} --preset {} --n 4 --to select ",
                                       (dir_ / "scene/images").string(), project().string(), preset_.string());
  auto r = testing::RunPlantnerf(base + "--strategy bogus");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("--strategy"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("bogus"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(project()));

  r = testing::RunPlantnerf(base + "--strategy uniform");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  Json select = Record()["stages"]["select"];
  EXPECT_EQ(select["summary"]["strategy"], "uniform");
  EXPECT_EQ(select["summary"]["selected"], Json::parse("[0, 4, 7, 11]"));  // 4 of 12, evenly spaced
  EXPECT_EQ(Record()["run_options"]["strategy"], "uniform");

  r = testing::RunPlantnerf(base + "--strategy visar");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("select: running (options changed)"), std::string::npos) << r.output;
  EXPECT_EQ(Record()["stages"]["select"]["summary"]["strategy"], "visar");
}

TEST_F(RunCli, BadInputIsAClearError) {
  auto r = testing::RunPlantnerf("run " + (dir_ / "missing.mp4").string() + " -o " + project().string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("missing.mp4"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(project()));
  WriteFileAtomic(dir_ / "notes.txt", "hello");
  r = testing::RunPlantnerf("run " + (dir_ / "notes.txt").string() + " -o " + project().string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("notes.txt: not a video"), std::string::npos) << r.output;
  // A dataset input has its poses: --poses-from makes no sense.
  r = testing::RunPlantnerf("run " + (dir_ / "scene").string() + " -o " + project().string() +
                            " --poses-from " + (dir_ / "scene").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("--poses-from"), std::string::npos) << r.output;
  r = testing::RunPlantnerf(Args("--from nowhere"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("nowhere"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(project()));
  // A corrupt project.json is named, not overwritten.
  WriteFileAtomic(project() / "project.json", "[1]");
  r = testing::RunPlantnerf(Args("--iters 5"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("project.json"), std::string::npos) << r.output;
  EXPECT_EQ(ReadFileToString(project() / "project.json"), "[1]");
}

}  // namespace
}  // namespace plantnerf
