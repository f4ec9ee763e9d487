// Issue #3 acceptance 2 and the CLI's error handling: `plantnerf select` on a real video writes N
// frames and selection.json; bad arguments exit with code 1 and a message naming the problem;
// `plantnerf pose` imports known poses and reports a missing COLMAP clearly.
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>

#include "core/util/json.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {
namespace fs = std::filesystem;
using testing::RunPlantnerf;

// Runs plantnerf with stderr discarded (for --json output on stdout).
testing::CommandResult RunPlantnerfStdout(const std::string& args) {
  return testing::RunCommand("(" + testing::PlantnerfBinary().string() + " " + args +
                             " 2>/dev/null)");
}

void ExpectContains(const std::string& message, const std::string& part) {
  EXPECT_NE(message.find(part), std::string::npos) << "output: \"" << message << "\"";
}

TEST(SelectCli, CupVideoGivesFifteenFramesAndSelectionJson) {
  PLANTNERF_SHARED_DATA_OR_SKIP(videos, "opencv-sample-videos");
  testing::TempDir project;
  const auto result = RunPlantnerf(fmt::format(
      "select {} -n 15 -o {}", (videos / "cup.mp4").string(), (project / "frames").string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  ExpectContains(result.output, "selected 15 of 217 frames");
  const auto files = testing::ListFiles(project / "frames");
  ASSERT_EQ(files.size(), 16u);
  EXPECT_EQ(std::count_if(files.begin(), files.end(),
                          [](const std::string& f) { return f.ends_with(".png"); }),
            15);
  const Json selection = ReadJsonFile(project / "frames" / "selection.json");
  EXPECT_EQ(selection.at("frames").size(), 217u);
  EXPECT_EQ(selection.at("selected").size(), 15u);
  for (const auto& f : selection.at("frames")) {
    ASSERT_TRUE(f.contains("raw") && f.contains("normalized") && f.contains("score"));
    ASSERT_TRUE(f.contains("reason"));
    if (f.at("kept")) EXPECT_TRUE(fs::exists(project / "frames" / f.at("file").get<std::string>()));
  }
  // Kept frames are at least ω = 5 apart.
  const auto kept = selection.at("selected").get<std::vector<int>>();
  for (size_t k = 1; k < kept.size(); ++k) EXPECT_GE(kept[k] - kept[k - 1], 5);
}

TEST(SelectCli, JsonSummaryAndUniformStrategy) {
  PLANTNERF_SHARED_DATA_OR_SKIP(videos, "opencv-sample-videos");
  testing::TempDir project;
  const auto result =
      RunPlantnerfStdout(fmt::format("--json select {} -n 10 -o {} --strategy uniform ",
                                     (videos / "box.mp4").string(), (project / "frames").string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const Json summary = Json::parse(result.output);
  EXPECT_EQ(summary.at("strategy"), "uniform");
  EXPECT_EQ(summary.at("num_selected"), 10);
  EXPECT_EQ(summary.at("selected").front(), 0);
  EXPECT_EQ(summary.at("selected").back(), summary.at("num_decoded").get<int>() - 1);
}

TEST(SelectCli, HeaderFrameCountThatLiesIsHandled) {
  PLANTNERF_SHARED_DATA_OR_SKIP(videos, "opencv-sample-videos");
  testing::TempDir project;
  // tree.avi announces 444 frames but stores 68.
  const auto result =
      RunPlantnerfStdout(fmt::format("--json select {} -n 8 -o {} ", (videos / "tree.avi").string(),
                                     (project / "frames").string()));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const Json summary = Json::parse(result.output);
  EXPECT_LT(summary.at("num_decoded").get<int>(), 444);
  EXPECT_EQ(summary.at("num_selected"), 8);
}

TEST(SelectCli, BadArgumentsExitWithAMessage) {
  testing::TempDir dir;
  struct Case {
    std::string args;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {fmt::format("select {} -n 15 -o {}", (dir / "missing.mp4").string(), (dir / "o").string()),
       "no such file"},
      {fmt::format("select {} -n 2 -o {}", dir.path().string(), (dir / "o").string()),
       "from 3 to"},  // the bound CLI11 states (at least 3 frames)
      {fmt::format("select {} -n 5 -o {} --weights 0.5,x,0.5", dir.path().string(),
                   (dir / "o").string()),
       "--weights"},
      {fmt::format("select {} -n 5 -o {} --strategy best", dir.path().string(),
                   (dir / "o").string()),
       "unknown frame-selection strategy"},
      {fmt::format("select {} -n 5 -o {}", dir.path().string(), (dir / "o").string()), "no images"},
  };
  for (const auto& c : cases) {
    const auto result = RunPlantnerf(c.args);
    EXPECT_EQ(result.exit_code, 1) << c.args << "\n" << result.output;
    ExpectContains(result.output, c.expected);
  }
}

TEST(PoseCli, ImportsKnownPosesAndReportsMissingColmap) {
  PLANTNERF_SHARED_DATA_OR_SKIP(romi, "romi-arabidopsis-real");
  testing::TempDir project;
  const auto imported = RunPlantnerfStdout(
      fmt::format("--json pose {} --from {} ", project.path().string(), romi.string()));
  ASSERT_EQ(imported.exit_code, 0) << imported.output;
  const Json summary = Json::parse(imported.output);
  EXPECT_EQ(summary.at("method"), "import");
  EXPECT_EQ(summary.at("num_frames"), 60);
  EXPECT_TRUE(fs::exists(project / "poses" / "transforms.json"));

  testing::TempDir empty_project;
  fs::create_directories(empty_project / "frames");
  fs::copy_file(romi / "images" / "00000_rgb.jpg", empty_project / "frames" / "00000_rgb.jpg");
  const auto missing = RunPlantnerf(
      fmt::format("pose {} --colmap /nonexistent/colmap", empty_project.path().string()));
  EXPECT_EQ(missing.exit_code, 1) << missing.output;
  ExpectContains(missing.output, "COLMAP executable not found");
}

TEST(PoseCli, ColmapFailureSaysHowManyRegisteredAndWhatToDo) {
  testing::TempDir project;
  fs::create_directories(project / "frames");
  // Three frames of independent noise: features, but no consistent geometry.
  cv::RNG rng(5);
  for (int i = 0; i < 3; ++i) {
    cv::Mat image(240, 320, CV_8UC3);
    rng.fill(image, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(255));
    cv::GaussianBlur(image, image, cv::Size(0, 0), 1.5);
    ASSERT_TRUE(cv::imwrite((project / "frames" / fmt::format("{:06d}.png", i)).string(), image));
  }
  const auto result = RunPlantnerf(fmt::format("--threads 2 pose {}", project.path().string()));
  EXPECT_EQ(result.exit_code, 1) << result.output;
  ExpectContains(result.output, "of 3 frames registered");
  ExpectContains(result.output, "more frames");
  EXPECT_TRUE(fs::exists(project / "poses" / "colmap.log"));
  EXPECT_FALSE(fs::exists(project / "poses" / "transforms.json"));
}

}  // namespace
}  // namespace plantnerf
