// `plantnerf batch` on three tiny sphere datasets (one calibration, one test, one train plant):
// every plant runs, the store is built from the calibration plant's residuals and applied to the
// test plant, a rerun redoes nothing; bad manifests are clear errors naming the file.
#include <gtest/gtest.h>

#include <filesystem>

#include "core/util/json.h"
#include "tests/app/run_helpers.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {
namespace fs = std::filesystem;
using namespace testing::run;

TEST(BatchCli, ThreePlantsCalibrationAppliedToTheTestPlantThenNothingRedone) {
  testing::TempDir dir;
  for (const char* name : {"scene_a", "scene_b", "scene_c"}) MakeSphereDataset(dir / name, 10);
  const fs::path preset = WriteTinyPreset(dir.path());
  const fs::path batch = dir / "batch";
  WriteFileAtomic(batch / "manifest.json", fmt::format(R"({{
    "name": "tiny",
    "defaults": {{"preset": "{}", "iters": 20, "K": 2, "mesh_resolution": 24, "guide_passes": 2,
                 "guide_size": 8, "holdout_every": 3}},
    "plants": [
      {{"name": "cal1", "input": "../scene_a", "role": "calibration"}},
      {{"name": "test1", "input": "../scene_b", "role": "test", "alpha": 0.2}},
      {{"name": "train1", "input": "../scene_c", "role": "train"}}
    ]}})", preset.string()));
  auto r = testing::RunPlantnerf("batch " + (batch / "manifest.json").string() + " --threads 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json status = ReadJsonFile(batch / "batch.json");
  EXPECT_EQ(status["status"], "done");
  EXPECT_EQ(status["stages"]["calibrate"]["status"], "done");
  EXPECT_EQ(status["plants"]["test1"]["role"], "test");
  EXPECT_TRUE(fs::exists(batch / "calibration/calibration.json"));
  EXPECT_TRUE(fs::exists(batch / "calibration/scores.bin"));
  const Json store = ReadJsonFile(batch / "calibration/calibration.json");
  EXPECT_NE(store.dump().find("cal1"), std::string::npos) << store.dump();
  EXPECT_EQ(store.dump().find("test1"), std::string::npos) << "a test plant calibrated the store";
  for (const char* plant : {"cal1", "test1", "train1"}) {
    EXPECT_TRUE(fs::exists(batch / plant / "report.html")) << plant;
    EXPECT_EQ(ReadJsonFile(batch / plant / "project.json")["stages"]["report"]["status"], "done") << plant;
  }
  // The test plant got the store; the others none.
  const Json test1 = ReadJsonFile(batch / "test1/project.json");
  // Recorded relative to the project (the batch folder can move): <batch>/calibration.
  EXPECT_EQ(test1["stages"]["calibration"]["options"]["store"], "../calibration");
  EXPECT_TRUE(fs::exists(batch / "test1/calibration/calibration.json"));
  EXPECT_EQ(test1["stages"]["mesh"]["options"]["alpha"], 0.2);
  EXPECT_FALSE(fs::exists(batch / "cal1/calibration"));
  // Rerun: nothing runs.
  r = testing::RunPlantnerf("batch " + (batch / "manifest.json").string() + " --threads 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(Count(r.output, ": running"), 0) << r.output;
  EXPECT_NE(r.output.find("[batch] [1/1] calibrate: skipped (up to date)"), std::string::npos) << r.output;
}

TEST(BatchCli, BadManifestIsAClearError) {
  testing::TempDir dir;
  WriteFileAtomic(dir / "m.json", R"({"name": "x", "plants": [{"name": "p", "input": "nope.mp4", "role": "test"}]})");
  auto r = testing::RunPlantnerf("batch " + (dir / "m.json").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("m.json: plants[0].input"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("nope.mp4"), std::string::npos) << r.output;
  WriteFileAtomic(dir / "m.json", R"({"name": "x", "plants": [{"name": "p", "input": ".", "role": "boss"}]})");
  r = testing::RunPlantnerf("batch " + (dir / "m.json").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("plants[0].role"), std::string::npos) << r.output;
  r = testing::RunPlantnerf("batch " + (dir / "absent.json").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("absent.json"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "batch.json"));
}

}  // namespace
}  // namespace plantnerf
