// `plantnerf batch` for clusters, without a cluster: a failing plant does not stop the others
// (keep-going, the reason recorded, calibration from the plants that finished); the phases run
// one plant at a time (--phase, --plant, --shard) give the same store as a whole local run;
// a copied batch folder is up to date where it lands; --slurm --dry-run prints the job chain.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "core/util/json.h"
#include "tests/app/run_helpers.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {
namespace fs = std::filesystem;
using namespace testing::run;

// A manifest of `plants` (name, input folder, role) with the cheap defaults.
void WriteManifest(const fs::path& path, const fs::path& preset,
                   const std::vector<std::array<std::string, 3>>& plants, int mesh_resolution = 24) {
  std::string list;
  for (const auto& [name, input, role] : plants) {
    list += fmt::format(R"({}{{"name": "{}", "input": "{}", "role": "{}"}})", list.empty() ? "" : ",\n",
                        name, input, role);
  }
  WriteFileAtomic(path, fmt::format(R"({{
    "name": "tiny",
    "defaults": {{"preset": "{}", "iters": 20, "K": 2, "mesh_resolution": {}, "guide_passes": 2,
                 "guide_size": 8, "holdout_every": 3}},
    "plants": [{}]}})", preset.string(), mesh_resolution, list));
}

// Breaks one image of a sphere dataset (the dataset still detects; training cannot load it).
void CorruptOneImage(const fs::path& dataset) {
  WriteFileAtomic(dataset / "images" / "view_01.png", "this is not a PNG");
}

TEST(BatchCluster, AFailingPlantIsRecordedAndTheOthersFinish) {
  testing::TempDir dir;
  MakeSphereDataset(dir / "batch/inputs/a", 10);
  MakeSphereDataset(dir / "batch/inputs/b", 10);
  MakeSphereDataset(dir / "batch/inputs/bad", 10);
  CorruptOneImage(dir / "batch/inputs/bad");
  const fs::path preset = WriteTinyPreset(dir.path());
  const fs::path batch = dir / "batch";
  WriteManifest(batch / "manifest.json", preset,
                {{"cal1", "inputs/a", "calibration"}, {"bad1", "inputs/bad", "calibration"},
                 {"test1", "inputs/b", "test"}});
  auto r = testing::RunPlantnerf("batch " + (batch / "manifest.json").string() + " --threads 2");
  EXPECT_EQ(r.exit_code, 1) << r.output;  // a plant failed: exit 1, after the others ran
  EXPECT_NE(r.output.find("calibration from 1 of 2 calibration plants"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("== 1 failed plant"), std::string::npos) << r.output;
  // The broken image is met first by the masks stage (it reads every frame), before training.
  EXPECT_NE(r.output.find("bad1 (plants, stage masks)"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(batch / "test1/report.html"));
  EXPECT_TRUE(fs::exists(batch / "cal1/report.html"));
  const Json bad = ReadJsonFile(batch / "status/bad1.json");
  EXPECT_EQ(bad["state"], "failed");
  EXPECT_EQ(bad["stage"], "masks");
  EXPECT_NE(bad["reason"].get<std::string>().find("view_01.png"), std::string::npos) << bad.dump();
  EXPECT_EQ(ReadJsonFile(batch / "status/test1.json")["state"], "done");
  EXPECT_EQ(ReadJsonFile(batch / "status/test1.json")["phase"], "test");
  const Json record = ReadJsonFile(batch / "batch.json");
  EXPECT_EQ(record["status"], "done with failures");
  ASSERT_EQ(record["failed"].size(), 1u) << record.dump();
  EXPECT_EQ(record["failed"][0]["plant"], "bad1");
  const Json store = ReadJsonFile(batch / "calibration/calibration.json");
  EXPECT_EQ(store.dump().find("bad1"), std::string::npos) << "a failed plant calibrated the store";
  // --status: the table names the failure and its reason.
  r = testing::RunPlantnerf("batch " + (batch / "manifest.json").string() + " --status");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("3 plants: 2 done, 1 failed"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("view_01.png"), std::string::npos) << r.output;
  // --fail-fast stops at the failure (the later test plant does not run again).
  r = testing::RunPlantnerf("batch " + (batch / "manifest.json").string() + " --threads 2 --fail-fast --plant bad1");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("view_01.png"), std::string::npos) << r.output;
}

TEST(BatchCluster, PhasesPerPlantEqualALocalRunAndACopiedBatchIsUpToDate) {
  testing::TempDir dir;
  for (const char* name : {"a", "b", "c"}) MakeSphereDataset(dir / "inputs" / name, 10);
  const fs::path preset = WriteTinyPreset(dir.path());
  const std::vector<std::array<std::string, 3>> plants = {
      {"cal1", "../inputs/a", "calibration"}, {"cal2", "../inputs/b", "calibration"}, {"test1", "../inputs/c", "test"}};
  // The whole batch locally, at one thread.
  WriteManifest(dir / "local/manifest.json", preset, plants);
  auto r = testing::RunPlantnerf("batch " + (dir / "local/manifest.json").string() + " --threads 1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // The same batch as a scheduler runs it: one call per plant and phase.
  const fs::path sharded = dir / "sharded";
  WriteManifest(sharded / "manifest.json", preset, plants);
  const std::string m = (sharded / "manifest.json").string() + " --threads 1";
  for (const char* shard : {"0/2", "1/2"}) {
    r = testing::RunPlantnerf("batch " + m + " --phase plants --shard " + shard);
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  EXPECT_FALSE(fs::exists(sharded / "batch.json")) << "plant tasks must not write the shared batch.json";
  r = testing::RunPlantnerf("batch " + (sharded / "manifest.json").string() + " --status");
  EXPECT_NE(r.output.find("pending (calibration)"), std::string::npos) << r.output;
  r = testing::RunPlantnerf("batch " + m + " --phase calibrate");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("calibration from 2 of 2 calibration plants"), std::string::npos) << r.output;
  r = testing::RunPlantnerf("batch " + m + " --phase test --plant test1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = testing::RunPlantnerf("batch " + m + " --phase summary");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("3 plants: 3 done"), std::string::npos) << r.output;
  EXPECT_EQ(ReadJsonFile(dir / "local/calibration/calibration.json")["q_hat"],
            ReadJsonFile(sharded / "calibration/calibration.json")["q_hat"]);
  EXPECT_EQ(ReadFileToString(dir / "local/test1/maps/residuals.bin"),
            ReadFileToString(sharded / "test1/maps/residuals.bin"));

  // Copy the finished batch folder (keeping mtimes, as cp -a and rsync -a do) beside itself:
  // everything is up to date there.
  const fs::path moved = dir / "moved";
  ASSERT_EQ(std::system(("cp -a " + (dir / "local").string() + " " + moved.string()).c_str()), 0);
  r = testing::RunPlantnerf("batch " + (moved / "manifest.json").string() + " --threads 1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(Count(r.output, ": running"), 0) << r.output;
  EXPECT_NE(r.output.find("[batch] [1/1] calibrate: skipped (up to date)"), std::string::npos) << r.output;
  // A changed option reruns what depends on it: mesh (and the stages after it), not training.
  WriteManifest(moved / "manifest.json", preset, plants, /*mesh_resolution=*/20);
  r = testing::RunPlantnerf("batch " + (moved / "manifest.json").string() + " --threads 1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(Count(r.output, "train: running"), 0) << r.output;
  EXPECT_EQ(Count(r.output, "uncertainty: running"), 0) << r.output;
  EXPECT_EQ(Count(r.output, "mesh: running (options changed)"), 3) << r.output;
  EXPECT_NE(r.output.find("[batch] [1/1] calibrate: skipped (up to date)"), std::string::npos) << r.output;
  // The original is untouched by the copy's run (it still has the old mesh options).
  EXPECT_EQ(ReadJsonFile(dir / "local/cal1/project.json")["stages"]["mesh"]["options"]["resolution"], 24);
}

TEST(BatchCluster, SlurmDryRunPrintsTheJobChain) {
  testing::TempDir dir;
  for (const char* name : {"a", "b"}) MakeSphereDataset(dir / name, 6);
  const fs::path preset = WriteTinyPreset(dir.path());
  WriteManifest(dir / "m.json", preset, {{"cal1", "a", "calibration"}, {"test1", "b", "test"}, {"t2", "b", "test"}});
  WriteFileAtomic(dir / "slurm.json", R"({"partition": "cpu", "sbatch": ["--account=lab"], "max_parallel": 8,
    "jobs": {"plants": {"time": "02:00:00", "cpus_per_task": 8}}})");
  auto r = testing::RunPlantnerf("batch " + (dir / "m.json").string() + " -o " + (dir / "b").string() +
                                 " --slurm --dry-run --slurm-config " + (dir / "slurm.json").string() +
                                 " --mem 12G --checkpoint-minutes 5");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* needle :
       {"#SBATCH --array=0-2%8", "#SBATCH --array=0-1%8", "#SBATCH --partition=cpu", "#SBATCH --account=lab",
        "#SBATCH --cpus-per-task=8", "#SBATCH --mem=12G", "#SBATCH --time=02:00:00", "#SBATCH --requeue",
        "PLANTS=('cal1' 'test1' 't2')", "PLANTS=('test1' 't2')", "--phase plants --plant \"${PLANTS[$SLURM_ARRAY_TASK_ID]}\"",
        "--phase calibrate", "--phase test", "--phase summary", "--dependency=afterany:$last",
        "'--checkpoint-minutes' '5'", " eval "}) {
    EXPECT_NE(r.output.find(needle), std::string::npos) << needle << "\n" << r.output;
  }
  EXPECT_FALSE(fs::exists(dir / "b/slurm")) << "--dry-run wrote files";
  // A bad config key is a clear error naming the file and the key.
  WriteFileAtomic(dir / "slurm.json", R"({"partitions": "cpu"})");
  r = testing::RunPlantnerf("batch " + (dir / "m.json").string() + " --slurm --dry-run --slurm-config " +
                            (dir / "slurm.json").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("slurm.json"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("partitions"), std::string::npos) << r.output;
  // A bad shard and an unknown plant too.
  r = testing::RunPlantnerf("batch " + (dir / "m.json").string() + " --shard 2/2");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("--shard"), std::string::npos) << r.output;
  r = testing::RunPlantnerf("batch " + (dir / "m.json").string() + " --plant nobody");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("nobody"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace plantnerf
