// `plantnerf eval` on a tiny fake benchmark (residual files with a known score distribution):
// it writes tables.md, results.json and a self-contained report.html; a missing or empty
// benchmark is exit 1 with the path named and nothing written.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "core/util/file.h"
#include "core/util/json.h"
#include "tests/core/eval/fake_benchmark.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {

TEST(EvalCommand, WritesTablesAndReport) {
  testing::TempDir dir;
  testing::WriteFakeBenchmark(dir / "bench", 6, 400);
  const auto out = dir / "results";
  const testing::CommandResult r = testing::RunPlantnerf(
      "eval " + (dir / "bench").string() + " -o " + out.string() +
      " --folds 3 --alpha 0.1,0.2 --resamples 200");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string md = ReadFileToString(out / "tables.md");
  for (const char* table : {"Table 3", "Table 5", "Table 6", "Table 7", "Table 9", "Table 10",
                            "Table 11"}) {
    EXPECT_NE(md.find(table), std::string::npos) << table;
  }
  EXPECT_NE(md.find("plantnerf eval"), std::string::npos);
  EXPECT_NE(md.find("| conformal |"), std::string::npos);
  const Json j = ReadJsonFile(out / "results.json");
  EXPECT_EQ(j["plants"].size(), 6u);
  EXPECT_EQ(j["folds_used"], 3);
  EXPECT_EQ(j["options"]["alphas"].size(), 2u);
  const std::string html = ReadFileToString(out / "report.html");
  EXPECT_EQ(html.find("http"), std::string::npos);
  EXPECT_NE(html.find("<svg"), std::string::npos);
  EXPECT_NE(html.find("reliability diagram"), std::string::npos);
  EXPECT_EQ(testing::ListFiles(out),
            (std::vector<std::string>{"report.html", "results.json", "tables.md"}));
}

TEST(EvalCommand, RealProjectsGetTheirRows) {
  testing::TempDir dir;
  testing::WriteFakeBenchmark(dir / "bench", 6, 400);
  testing::WriteFakeRealProject(dir / "fox", 2.0);
  const auto out = dir / "results";
  testing::CommandResult r = testing::RunPlantnerf(
      "eval " + (dir / "bench").string() + " -o " + out.string() + " --folds 3 --resamples 200 --real " +
      (dir / "fox").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string md = ReadFileToString(out / "tables.md");
  EXPECT_NE(md.find("| fox | 4 |"), std::string::npos) << md;
  EXPECT_NE(md.find("--real " + (dir / "fox").string()), std::string::npos);  // the command
  const Json j = ReadJsonFile(out / "results.json");
  ASSERT_EQ(j["real"].size(), 1u);
  EXPECT_EQ(j["real"][0]["within_scene"]["test_rays"], 800);
  // A real project without residuals: exit 1 naming it, nothing written.
  std::filesystem::create_directories(dir / "empty_project");
  r = testing::RunPlantnerf("eval " + (dir / "bench").string() + " -o " + (dir / "r2").string() +
                            " --real " + (dir / "empty_project").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("empty_project"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "r2"));
}

TEST(EvalCommand, MissingOrEmptyBenchmarkIsExit1) {
  testing::TempDir dir;
  const auto out = dir / "results";
  testing::CommandResult r =
      testing::RunPlantnerf("eval " + (dir / "no_such_bench").string() + " -o " + out.string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("no_such_bench"), std::string::npos) << r.output;
  std::filesystem::create_directories(dir / "empty");
  r = testing::RunPlantnerf("eval " + (dir / "empty").string() + " -o " + out.string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("empty benchmark"), std::string::npos) << r.output;
  r = testing::RunPlantnerf("eval " + (dir / "empty").string() + " -o " + out.string() +
                            " --alpha 0.1,x");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("--alpha"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(out));
}

}  // namespace
}  // namespace plantnerf
