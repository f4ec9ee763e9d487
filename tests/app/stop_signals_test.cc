// SIGTERM and SIGHUP (how Slurm, Kubernetes and a closed terminal stop a job) during training in
// `plantnerf train`, `run` and `batch`: the command stops after the current step with a
// checkpoint, records "interrupted", exits with 75 (kExitStopped: resumable, requeue-friendly);
// the same command run again continues, and its model is bit for bit the model of a run that was
// never stopped.
#include <gtest/gtest.h>

#include <csignal>
#include <functional>
#include <filesystem>
#include <string>

#include "core/pipeline/interrupt.h"
#include "core/model/checkpoint.h"
#include "core/util/json.h"
#include "tests/app/run_helpers.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {
namespace fs = std::filesystem;
using namespace testing::run;
using model::Checkpoint;
using model::ReadCheckpoint;

constexpr int kIterations = 400;

// Every trained value of `a` equals `b`'s (parameters, Adam moments, steps).
void ExpectSameModel(const fs::path& a, const fs::path& b) {
  const Checkpoint ca = ReadCheckpoint(a), cb = ReadCheckpoint(b);
  EXPECT_EQ(ca.step, cb.step);
  EXPECT_EQ(ca.adam_step, cb.adam_step);
  EXPECT_EQ(ca.block_names, cb.block_names);
  EXPECT_TRUE(ca.values == cb.values) << a << " and " << b << " differ in their parameters";
  EXPECT_TRUE(ca.adam_m == cb.adam_m);
  EXPECT_TRUE(ca.adam_v == cb.adam_v);
}

// One command shape: its arguments for an output folder, and where its checkpoint lands.
struct Shape {
  std::string name;
  std::function<std::string(const fs::path& out, bool again)> args;
  std::function<fs::path(const fs::path& out)> checkpoint;
  std::function<void(const fs::path& out)> expect_interrupted;  // the record after the stop
};

class StopSignals : public ::testing::Test {
 protected:
  void SetUp() override {
    MakeSphereDataset(dir_ / "scene", 10);
    preset_ = WriteTinyPreset(dir_.path());
  }

  // Runs the reference, then for SIGTERM and SIGHUP: start, wait for the first checkpoint,
  // signal, expect 75 and an early checkpoint; rerun; expect the reference's model.
  void StopAndContinue(const Shape& shape) {
    const fs::path ref = dir_ / (shape.name + "_ref");
    const auto r = testing::RunPlantnerf(shape.args(ref, false));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    ASSERT_EQ(ReadCheckpoint(shape.checkpoint(ref)).step, kIterations);
    for (const int signal : {SIGTERM, SIGHUP}) {
      SCOPED_TRACE(shape.name + (signal == SIGTERM ? " SIGTERM" : " SIGHUP"));
      const fs::path out = dir_ / fmt::format("{}_{}", shape.name, signal);
      {
        Child child(shape.args(out, false), dir_ / "child.log");
        ASSERT_TRUE(WaitForFile(&child, shape.checkpoint(out))) << child.Log();
        child.Signal(signal);
        ASSERT_EQ(child.Wait(), kExitStopped) << child.Log();
        EXPECT_NE(child.Log().find(signal == SIGTERM ? "SIGTERM" : "SIGHUP"), std::string::npos)
            << child.Log();
      }
      const int64_t stopped_at = ReadCheckpoint(shape.checkpoint(out)).step;
      EXPECT_GE(stopped_at, 10);
      EXPECT_LT(stopped_at, kIterations) << "the run ended before the signal: make it longer";
      if (shape.expect_interrupted) shape.expect_interrupted(out);
      const auto again = testing::RunPlantnerf(shape.args(out, true));
      ASSERT_EQ(again.exit_code, 0) << again.output;
      EXPECT_NE(again.output.find("resuming from step"), std::string::npos) << again.output;
      ExpectSameModel(shape.checkpoint(out), shape.checkpoint(ref));
    }
  }

  std::string Common() const {
    return fmt::format("--preset {} --iters {} --threads 2", preset_.string(), kIterations);
  }

  testing::TempDir dir_;
  fs::path preset_;
};

TEST_F(StopSignals, Train) {
  StopAndContinue({"train",
                   [&](const fs::path& out, bool again) {
                     return fmt::format("train {} -o {} {}{}", (dir_ / "scene").string(),
                                        out.string(), Common(), again ? " --resume" : "");
                   },
                   [](const fs::path& out) { return out / "model/checkpoint.bin"; },
                   nullptr});
}

TEST_F(StopSignals, Run) {
  StopAndContinue({"run",
                   [&](const fs::path& out, bool) {
                     return fmt::format("run {} -o {} --to train {}", (dir_ / "scene").string(),
                                        out.string(), Common());
                   },
                   [](const fs::path& out) { return out / "model/checkpoint.bin"; },
                   [](const fs::path& out) {
                     const Json record = ReadJsonFile(out / "project.json");
                     EXPECT_EQ(record["stages"]["train"]["status"], "interrupted");
                     EXPECT_EQ(record["status"], "interrupted");
                   }});
}

TEST_F(StopSignals, Batch) {
  StopAndContinue({"batch",
                   [&](const fs::path& out, bool again) {
                     if (!again) WriteFileAtomic(out / "manifest.json",
                                     fmt::format(R"({{"name": "stop",
                       "defaults": {{"preset": "{}", "iters": {}, "K": 2, "mesh_resolution": 24,
                                    "guide_passes": 2, "guide_size": 8}},
                       "plants": [{{"name": "p1", "input": "{}", "role": "train"}}]}})",
                                                 preset_.string(), kIterations,
                                                 (dir_ / "scene").string()));
                     return fmt::format("batch {} --threads 2", (out / "manifest.json").string());
                   },
                   [](const fs::path& out) { return out / "p1/model/checkpoint.bin"; },
                   [](const fs::path& out) {
                     EXPECT_EQ(ReadJsonFile(out / "batch.json")["status"], "interrupted");
                   }});
}

}  // namespace
}  // namespace plantnerf
