// The resume rule of RunStages with small fake stages that write a file each and count their runs:
// a rerun redoes nothing; a changed option reruns that stage and every later one; a changed input
// or a missing output reruns; an interrupted stage is resumed (and the stages after it wait); a
// failing stage is recorded as failed with its message; --from and --force.
#include <gtest/gtest.h>

#include <chrono>
#include <map>

#include "core/pipeline/stage_runner.h"
#include "core/util/file.h"
#include "tests/testing.h"

namespace plantnerf::pipeline {
namespace {
namespace fs = std::filesystem;

struct FakeOptions {
  int value = 0;
  bool IsValid(std::string* error) const {
    if (value < 0 && error) *error = "value must be ≥ 0";
    return value >= 0;
  }
  Json ToJson() const { return {{"value", value}}; }
};

struct FakeSummary {
  std::string message;
  Json ToJson() const { return {{"message", message}}; }
};

class Runner : public ::testing::Test {
 protected:
  // Stages a → b → c; b reads input.txt; each writes <name>.out.
  std::vector<StageSpec> Stages() {
    std::vector<StageSpec> stages;
    for (const std::string name : {"a", "b", "c"}) {
      std::vector<fs::path> inputs;
      if (name == "b") inputs.push_back(dir_ / "input.txt");
      stages.push_back(MakeStage(name, FakeOptions{values_[name]}, inputs, {dir_ / (name + ".out")},
                                 [this, name](const StageContext& context) -> StageOutcome {
                                   ++runs_[name];
                                   resumed_[name] = context.resume;
                                   if (fail_ == name) throw UserError(name + ".cfg", "broken on purpose");
                                   if (stop_ == name) {
                                     if (context.record_progress) context.record_progress({{"step", 7}});
                                     return {StageStatus::kInterrupted, Json::object(), ""};
                                   }
                                   WriteFileAtomic(dir_ / (name + ".out"), "ok");
                                   return {StageStatus::kDone, FakeSummary{"ran " + name}.ToJson(), ""};
                                 }));
    }
    return stages;
  }
  StagesSummary Run(StageRunOptions options = {}) {
    options.print = false;
    RecordFile record(dir_ / "project.json");
    return RunStages(&record, Stages(), options, StageContext{});
  }
  std::string Status(const std::string& stage) {
    return ReadJsonFile(dir_ / "project.json")["stages"][stage]["status"];
  }
  std::vector<std::string> Statuses(const StagesSummary& s) {
    std::vector<std::string> out;
    for (const auto& r : s.stages) out.push_back(r.status);
    return out;
  }

  void SetUp() override { WriteFileAtomic(dir_ / "input.txt", "v1"); }

  testing::TempDir tmp_;
  fs::path dir_ = tmp_.path();
  std::map<std::string, int> values_;
  std::map<std::string, int> runs_;
  std::map<std::string, bool> resumed_;
  std::string fail_, stop_;
};

using V = std::vector<std::string>;

TEST_F(Runner, RerunSkipsEverythingAndOptionChangeRerunsLaterStages) {
  EXPECT_EQ(Statuses(Run()), (V{"done", "done", "done"}));
  const auto mtime = fs::last_write_time(dir_ / "a.out");
  const StagesSummary again = Run();
  EXPECT_EQ(Statuses(again), (V{"skipped", "skipped", "skipped"}));
  EXPECT_EQ(again.stages[0].reason, "up to date");
  EXPECT_EQ(runs_, (std::map<std::string, int>{{"a", 1}, {"b", 1}, {"c", 1}}));
  EXPECT_EQ(fs::last_write_time(dir_ / "a.out"), mtime);
  EXPECT_NE(again.TimeTable().find("skipped (up to date)"), std::string::npos);

  values_["b"] = 5;
  const StagesSummary changed = Run();
  EXPECT_EQ(Statuses(changed), (V{"skipped", "done", "done"}));
  EXPECT_EQ(changed.stages[1].reason, "options changed");
  EXPECT_EQ(changed.stages[2].reason, "an earlier stage ran");
  EXPECT_EQ(runs_["a"], 1);
  EXPECT_EQ(runs_["c"], 2);
  const Json record = ReadJsonFile(dir_ / "project.json");
  EXPECT_EQ(record["stages"]["b"]["options"], Json({{"value", 5}}));
  EXPECT_EQ(record["stages"]["b"]["summary"]["message"], "ran b");
  EXPECT_TRUE(record["stages"]["b"].contains("wall_s"));
  EXPECT_TRUE(record["stages"]["b"].contains("finished"));
}

TEST_F(Runner, ChangedInputOrMissingOutputReruns) {
  Run();
  WriteFileAtomic(dir_ / "input.txt", "v2 longer");
  StagesSummary s = Run();
  EXPECT_EQ(Statuses(s), (V{"skipped", "done", "done"}));
  EXPECT_NE(s.stages[1].reason.find("input changed"), std::string::npos) << s.stages[1].reason;
  fs::remove(dir_ / "c.out");
  s = Run();
  EXPECT_EQ(Statuses(s), (V{"skipped", "skipped", "done"}));
  EXPECT_NE(s.stages[2].reason.find("output missing"), std::string::npos);
}

TEST_F(Runner, InterruptedStageResumesAndLaterStagesWait) {
  stop_ = "b";
  StagesSummary s = Run();
  EXPECT_TRUE(s.interrupted);
  EXPECT_EQ(Statuses(s), (V{"done", "interrupted"}));
  EXPECT_EQ(runs_["c"], 0);
  EXPECT_EQ(Status("b"), "interrupted");
  EXPECT_EQ(ReadJsonFile(dir_ / "project.json")["stages"]["b"]["progress"]["step"], 7);
  EXPECT_FALSE(resumed_["b"]);
  stop_.clear();
  s = Run();
  EXPECT_FALSE(s.interrupted);
  EXPECT_EQ(Statuses(s), (V{"skipped", "done", "done"}));
  EXPECT_TRUE(resumed_["b"]);   // same options and inputs: continue
  EXPECT_FALSE(resumed_["c"]);
  EXPECT_EQ(runs_["a"], 1);
}

TEST_F(Runner, InterruptedStageWithChangedOptionsStartsOver) {
  stop_ = "b";
  Run();
  stop_.clear();
  values_["b"] = 2;
  Run();
  EXPECT_FALSE(resumed_["b"]);
}

TEST_F(Runner, FailureIsRecordedAndRethrown) {
  fail_ = "b";
  try {
    Run();
    FAIL() << "no exception";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("broken on purpose"), std::string::npos);
  }
  EXPECT_EQ(Status("a"), "done");
  EXPECT_EQ(Status("b"), "failed");
  const Json record = ReadJsonFile(dir_ / "project.json");
  EXPECT_NE(record["stages"]["b"]["message"].get<std::string>().find("b.cfg"), std::string::npos);
  EXPECT_FALSE(record["stages"].contains("c"));
  fail_.clear();
  EXPECT_EQ(Statuses(Run()), (V{"skipped", "done", "done"}));
}

TEST_F(Runner, FromAndForce) {
  Run();
  StageRunOptions from;
  from.from = "b";
  EXPECT_EQ(Statuses(Run(from)), (V{"skipped", "done", "done"}));
  StageRunOptions force;
  force.force = true;
  EXPECT_EQ(Statuses(Run(force)), (V{"done", "done", "done"}));
  StageRunOptions bad;
  bad.from = "zzz";
  EXPECT_THROW(Run(bad), UserError);
}

TEST_F(Runner, InvalidOptionsAreAUserError) {
  values_["c"] = -1;
  EXPECT_THROW(Stages(), UserError);
}

}  // namespace
}  // namespace plantnerf::pipeline
