// The pipeline's report stage (core/pipeline/report_stage.h): option validation, the file it
// writes atomically, and the summary it returns.
#include "core/pipeline/report_stage.h"

#include <gtest/gtest.h>

#include "core/util/check.h"
#include "core/util/file.h"
#include "tests/core/eval/fake_benchmark.h"
#include "tests/testing.h"

namespace plantnerf::pipeline {
namespace {

TEST(ReportStageOptions, DefaultsValidBadValuesNamed) {
  ReportStageOptions o;
  std::string error;
  EXPECT_TRUE(o.IsValid(&error)) << error;
  o.max_heatmap_views = -1;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("max_heatmap_views"), std::string::npos);
  o = {};
  o.alphas = {0.1, 1.5};
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("1.5"), std::string::npos);
  EXPECT_EQ(ReportStageOptions{}.ToJson()["max_heatmap_views"], 3);
}

TEST(RunReportStage, WritesReportAndSummary) {
  testing::TempDir dir;
  testing::FakePlantSpec spec;
  spec.name = "plant";
  spec.rays = 300;
  testing::WriteFakePlant(dir.path(), spec);
  // <project>/calibration given but not a store (no calibration applied): not an error.
  ReportStageOptions o;
  o.calibration = dir / "plant" / "calibration";
  const ReportStageSummary s = RunReportStage(dir / "plant", o);
  EXPECT_EQ(s.html, dir / "plant" / "report.html");
  const std::string html = ReadFileToString(s.html);
  EXPECT_EQ(static_cast<int64_t>(html.size()), s.bytes);
  EXPECT_EQ(html.find("http"), std::string::npos);
  EXPECT_NE(html.find("Plant report: plant"), std::string::npos);
  // Training, stages and AUSE have content (train_summary.json and residuals exist).
  EXPECT_EQ(s.sections_run.size(), 3u);
  EXPECT_EQ(s.sections_missing.size(), 4u);
  EXPECT_EQ(testing::ListFiles(dir / "plant").size(), 3u);  // no temp file left behind
  EXPECT_TRUE(s.ToJson().contains("sections_missing"));
  EXPECT_THROW(RunReportStage(dir / "nope", o), UserError);
  o.max_image_width = 2;
  EXPECT_THROW(RunReportStage(dir / "plant", o), UserError);
}

}  // namespace
}  // namespace plantnerf::pipeline
