// A real single-node Slurm cluster (tests/cluster/slurm_cluster.sh: Debian's slurm-wlm + munge,
// slurmctld + slurmd as root, SLURM_CONF in a temporary folder) runs a 4-plant batch through
// `plantnerf batch --slurm --submit`:
//   * the results equal a local run of the same batch (the same q̂, the same residuals and so
//     the same coverage of the test plant);
//   * one plant has a corrupt input: its task fails with the reason recorded, the others finish
//     and the calibration says it used 2 of 3 calibration plants;
//   * the test plant's training task is requeued mid-training (`scontrol requeue`, which sends
//     SIGTERM and puts the task back in the queue, eligible again after ~2 min unless its
//     StartTime is reset): the requeued task resumes from its checkpoint.
// Job states are read with `scontrol -o show job` (no slurmdbd, so no sacct; and `sbatch --wait`
// would say 0 for a cancelled job). Skips when slurm-wlm is not installed.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <regex>
#include <sstream>
#include <thread>

#include "core/conformal/calibration_store.h"
#include "core/conformal/metrics.h"
#include "core/conformal/residual_file.h"
#include "core/util/json.h"
#include "tests/app/run_helpers.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {
namespace fs = std::filesystem;
using namespace testing::run;
using Clock = std::chrono::steady_clock;

std::string ClusterScript() {
  const char* s = std::getenv("PLANTNERF_CLUSTER_SCRIPT");
  return s ? s : "";
}

// The cluster for the lifetime of the object.
class Cluster {
 public:
  explicit Cluster(const fs::path& dir) : dir_(dir) {
    const auto r = testing::RunCommand(ClusterScript() + " start " + dir.string() + " 2");
    started_ = r.exit_code == 0;
    log_ = r.output;
    if (started_) setenv("SLURM_CONF", (dir / "slurm.conf").c_str(), 1);
  }
  ~Cluster() {
    testing::RunCommand(ClusterScript() + " stop " + dir_.string());
    unsetenv("SLURM_CONF");
  }
  bool started() const { return started_; }
  const std::string& log() const { return log_; }

 private:
  fs::path dir_;
  bool started_ = false;
  std::string log_;
};

// "JobState" and "ExitCode" of every record `scontrol -o show job ID` prints (one per array task),
// keyed by "JobId_TaskId" (or JobId).
std::map<std::string, std::pair<std::string, std::string>> JobStates(const std::string& id) {
  std::map<std::string, std::pair<std::string, std::string>> out;
  const auto r = testing::RunCommand("scontrol -o show job " + id);
  std::istringstream lines(r.output);
  static const std::regex job(R"(JobId=(\d+))"), array(R"(ArrayJobId=(\d+) ArrayTaskId=(\d+))"),
      state(R"(JobState=(\w+))"), code(R"(ExitCode=(\d+:\d+))");
  for (std::string line; std::getline(lines, line);) {
    std::smatch m, s, c;
    if (!std::regex_search(line, s, state) || !std::regex_search(line, c, code)) continue;
    std::string key;
    if (std::regex_search(line, m, array)) key = m[1].str() + "_" + m[2].str();
    else if (std::regex_search(line, m, job)) key = m[1].str();
    out[key] = {s[1].str(), c[1].str()};
  }
  return out;
}

bool Terminal(const std::string& state) {
  return state == "COMPLETED" || state == "FAILED" || state == "CANCELLED" || state == "TIMEOUT" ||
         state == "OUT_OF_MEMORY" || state == "NODE_FAIL";
}

// The train stage's last recorded checkpoint step in <project>/project.json (-1: none yet).
int64_t TrainCheckpointStep(const fs::path& project) {
  try {
    const Json j = ReadJsonFile(project / "project.json");
    const Json& train = j.at("stages").at("train");
    if (train.value("status", "") != "interrupted") return -1;
    return train.at("progress").at("step").get<int64_t>();
  } catch (const std::exception&) {
    return -1;
  }
}

double Coverage(const fs::path& store_dir, const fs::path& plant, double alpha) {
  const conformal::CalibrationStore store = conformal::LoadCalibrationStore(store_dir);
  const conformal::PlantResiduals res =
      conformal::ReadResidualFile(conformal::ResidualFilePath(plant), plant.filename().string());
  const conformal::PlantScores scores =
      res.Scores(store.metadata.source, store.metadata.epsilon, plant.string());
  return conformal::ComputeCoverage({scores}, store.Quantile().Quantile(alpha)).pooled;
}

// The test plant trains longer, so that the requeue lands mid-training.
constexpr int kPreemptedIterations = 150;

void WriteManifest(const fs::path& path, const fs::path& preset) {
  WriteFileAtomic(path, fmt::format(R"({{
    "name": "cluster",
    "defaults": {{"preset": "{}", "iters": 30, "K": 2, "mesh_resolution": 24, "guide_passes": 2,
                 "guide_size": 8, "holdout_every": 3}},
    "plants": [
      {{"name": "cal1", "input": "../inputs/a", "role": "calibration"}},
      {{"name": "cal2", "input": "../inputs/b", "role": "calibration"}},
      {{"name": "bad", "input": "../inputs/bad", "role": "calibration"}},
      {{"name": "test1", "input": "../inputs/c", "role": "test", "iters": {}}}
    ]}})", preset.string(), kPreemptedIterations));
}

TEST(SlurmBatch, ResultsEqualALocalRunWithAFailedPlantAndARequeuedTask) {
  if (ClusterScript().empty() || testing::RunCommand(ClusterScript() + " available").exit_code != 0) {
    GTEST_SKIP() << "slurm-wlm / munge not installed (scripts/setup-deps installs them)";
  }
  testing::TempDir dir;
  for (const char* name : {"a", "b", "c", "bad"}) MakeSphereDataset(dir / "inputs" / name, 10);
  WriteFileAtomic(dir / "inputs/bad/images/view_01.png", "not a PNG");
  const fs::path preset = WriteTinyPreset(dir.path());
  WriteManifest(dir / "local/manifest.json", preset);
  WriteManifest(dir / "slurm/manifest.json", preset);

  const auto t_local = Clock::now();
  auto r = testing::RunPlantnerf("batch " + (dir / "local/manifest.json").string() + " --threads 1");
  EXPECT_EQ(r.exit_code, 1) << r.output;  // the bad plant
  const double local_s = std::chrono::duration<double>(Clock::now() - t_local).count();
  ASSERT_TRUE(fs::exists(dir / "local/test1/report.html")) << r.output;

  const auto t0 = Clock::now();
  Cluster cluster(dir / "cluster");
  ASSERT_TRUE(cluster.started()) << cluster.log();
  const fs::path batch = dir / "slurm";
  WriteFileAtomic(dir / "slurm.json", R"({"time": "00:20:00", "mem": "1G", "cpus_per_task": 1,
                                          "eval_args": ["skip"]})");
  r = testing::RunPlantnerf("batch " + (batch / "manifest.json").string() + " --slurm --submit --slurm-config " +
                            (dir / "slurm.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json jobs = ReadJsonFile(batch / "slurm/jobs.json");
  const std::string plants = jobs["plants"], calibrate = jobs["calibrate"], test = jobs["test"],
                    eval = jobs["eval"];

  // Requeue the test plant's task (index 3) once its training has written a checkpoint.
  const std::string task = plants + "_3";
  int64_t step_at_requeue = -1;
  for (int i = 0; i < 1200 && step_at_requeue < 10; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    step_at_requeue = TrainCheckpointStep(batch / "test1");
  }
  ASSERT_GE(step_at_requeue, 10) << "training never checkpointed; " << testing::RunCommand("scontrol -o show job " + plants).output;
  ASSERT_LT(step_at_requeue, kPreemptedIterations) << "training finished before the requeue";
  r = testing::RunCommand("scontrol requeue " + task);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // A requeued job waits ~2 min (its begin time); make it eligible at once.
  bool eligible = false;
  for (int i = 0; i < 100 && !eligible; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    eligible = testing::RunCommand("scontrol update jobid=" + task + " StartTime=now").exit_code == 0 &&
               JobStates(task)[task].first == "PENDING";
  }
  EXPECT_TRUE(eligible) << testing::RunCommand("scontrol -o show job " + task).output;

  // Wait for the last job.
  std::string eval_state;
  for (int i = 0; i < 600 && !Terminal(eval_state); ++i) {
    std::this_thread::sleep_for(std::chrono::seconds(1));
    eval_state = JobStates(eval)[eval].first;
  }
  const double slurm_s = std::chrono::duration<double>(Clock::now() - t0).count();
  ASSERT_TRUE(Terminal(eval_state)) << testing::RunCommand("scontrol -o show job").output;
  std::cout << fmt::format("local batch {:.1f} s; cluster start + Slurm batch {:.1f} s; requeued at step {}\n",
                           local_s, slurm_s, step_at_requeue);

  // Job states: the bad plant's task failed (exit 1), every other task completed.
  const auto states = JobStates(plants);
  ASSERT_EQ(states.size(), 4u) << testing::RunCommand("scontrol -o show job " + plants).output;
  EXPECT_EQ(states.at(plants + "_2").first, "FAILED");
  EXPECT_EQ(states.at(plants + "_2").second, "1:0");
  for (const char* t : {"_0", "_1", "_3"}) EXPECT_EQ(states.at(plants + t).first, "COMPLETED") << t;
  EXPECT_EQ(JobStates(calibrate)[calibrate].first, "COMPLETED");
  EXPECT_EQ(JobStates(test)[test + "_0"].first, "COMPLETED");
  // The eval job's summary exits 1: a plant failed (the table says which).
  EXPECT_EQ(eval_state, "FAILED");
  const std::string eval_log = ReadFileToString(batch / ("slurm/logs/eval_" + eval + ".out"));
  EXPECT_NE(eval_log.find("4 plants: 3 done, 1 failed"), std::string::npos) << eval_log;

  // The failure is recorded with its reason; the calibration says how many plants it used.
  const Json bad = ReadJsonFile(batch / "status/bad.json");
  EXPECT_EQ(bad["state"], "failed");
  EXPECT_EQ(bad["stage"], "masks");  // the masks stage reads every frame first
  EXPECT_NE(bad["reason"].get<std::string>().find("view_01.png"), std::string::npos) << bad.dump();
  EXPECT_NE(bad["job"].get<std::string>().find(plants + "_2"), std::string::npos) << bad.dump();
  const std::string cal_log = ReadFileToString(batch / ("slurm/logs/calibrate_" + calibrate + ".out"));
  EXPECT_NE(cal_log.find("calibration from 2 of 3 calibration plants"), std::string::npos) << cal_log;

  // The requeued task resumed from its checkpoint.
  const std::string test1_log = ReadFileToString(batch / ("slurm/logs/plants_" + plants + "_3.out"));
  EXPECT_NE(test1_log.find("restart 1"), std::string::npos) << test1_log;
  EXPECT_NE(test1_log.find("resuming from step"), std::string::npos) << test1_log;
  const Json train = ReadJsonFile(batch / "test1/project.json")["stages"]["train"];
  EXPECT_EQ(train["status"], "done");
  EXPECT_EQ(train["summary"]["resumed"], true) << train.dump();

  // The same results as the local run: q̂, the test plant's residuals, its coverage.
  const Json q_local = ReadJsonFile(dir / "local/calibration/calibration.json")["q_hat"];
  const Json q_slurm = ReadJsonFile(batch / "calibration/calibration.json")["q_hat"];
  EXPECT_EQ(q_local, q_slurm);
  EXPECT_EQ(ReadFileToString(dir / "local/test1/maps/residuals.bin"),
            ReadFileToString(batch / "test1/maps/residuals.bin"));
  for (double alpha : {0.1, 0.2}) {
    const double local = Coverage(dir / "local/calibration", dir / "local/test1", alpha);
    const double slurm = Coverage(batch / "calibration", batch / "test1", alpha);
    EXPECT_EQ(local, slurm) << alpha;
    std::cout << fmt::format("test1 coverage at alpha {}: local {:.4f}, slurm {:.4f}\n", alpha, local, slurm);
  }
  EXPECT_TRUE(fs::exists(batch / "test1/report.html"));
}

}  // namespace
}  // namespace plantnerf
