// The COLMAP runner and the pose stage without the slow real-data run: options, a missing
// binary, the failure policy's message, the timeout, importing known poses.
// The slow real-data run (20 ROMI frames) is tests/core/frames/colmap_romi_test.cc (label slow).
#include "core/io/colmap_runner.h"

#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/io/dataset.h"
#include "core/io/transforms_json.h"
#include "core/util/check.h"
#include "core/util/json.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {
namespace fs = std::filesystem;

void ExpectContains(const std::string& message, const std::string& part) {
  EXPECT_NE(message.find(part), std::string::npos) << "message: \"" << message << "\"";
}

// A few noise images, so COLMAP has something to extract but nothing to reconstruct.
void WriteNoiseFrames(const fs::path& dir, int count) {
  fs::create_directories(dir);
  cv::RNG rng(11);
  for (int i = 0; i < count; ++i) {
    cv::Mat image(240, 320, CV_8UC3);
    rng.fill(image, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(255));
    cv::GaussianBlur(image, image, cv::Size(0, 0), 1.5);
    ASSERT_TRUE(cv::imwrite((dir / fmt::format("{:06d}.png", i)).string(), image));
  }
}

TEST(ColmapRunnerOptions, DefaultsAreValid) {
  std::string error;
  EXPECT_TRUE(ColmapRunnerOptions{}.IsValid(&error)) << error;
  EXPECT_TRUE(PoseStageOptions{}.IsValid(&error)) << error;
  EXPECT_EQ(ColmapRunnerOptions{}.camera_model, "OPENCV");
  EXPECT_EQ(ColmapRunnerOptions{}.matcher, "sequential");
  EXPECT_EQ(ColmapRunnerOptions{}.ToJson().at("min_registered"), 3);
}

TEST(ColmapRunnerOptions, RejectsBadValues) {
  const std::vector<std::pair<std::function<void(ColmapRunnerOptions*)>, std::string>> cases = {
      {[](auto* o) { o->matcher = "vocab_tree"; }, "matcher"},
      {[](auto* o) { o->camera_model = "FISHEYE"; }, "camera_model"},
      {[](auto* o) { o->timeout_s = 0; }, "timeout_s"},
      {[](auto* o) { o->min_registered = 1; }, "min_registered"},
      {[](auto* o) { o->max_mean_reprojection_error_px = -1; }, "max_mean_reprojection_error_px"},
      {[](auto* o) { o->max_image_size = 10; }, "max_image_size"},
      {[](auto* o) { o->sequential_overlap = 0; }, "sequential_overlap"},
      {[](auto* o) { o->colmap_binary = ""; }, "colmap_binary"},
      {[](auto* o) { o->sift_peak_threshold = 0; }, "sift_peak_threshold"},
      {[](auto* o) { o->num_threads = -1; }, "num_threads"},
  };
  for (const auto& [change, name] : cases) {
    ColmapRunnerOptions options;
    change(&options);
    std::string error;
    EXPECT_FALSE(options.IsValid(&error)) << name;
    ExpectContains(error, name);
  }
}

TEST(PoseStageOptions, BridgeFramesPerGapIsChecked) {
  PoseStageOptions options;
  EXPECT_EQ(options.bridge_frames_per_gap, 1);
  EXPECT_TRUE(options.colmap.register_remaining);
  options.bridge_frames_per_gap = -1;
  std::string error;
  EXPECT_FALSE(options.IsValid(&error));
  ExpectContains(error, "bridge_frames_per_gap: must lie in [0, 100] (got -1)");
  options.bridge_frames_per_gap = 2;
  EXPECT_TRUE(options.IsValid(&error)) << error;
}

TEST(ColmapRunner, FindsTheInstalledBinaryAndNotAMissingOne) {
  EXPECT_TRUE(FindColmapBinary("colmap").has_value()) << "colmap is not installed";
  EXPECT_FALSE(FindColmapBinary("colmap-does-not-exist").has_value());
  EXPECT_FALSE(FindColmapBinary("/nonexistent/bin/colmap").has_value());
}

TEST(ColmapRunner, MissingColmapIsAClearError) {
  testing::TempDir project;
  WriteNoiseFrames(project / "frames", 3);
  PoseStageOptions options;
  options.colmap.colmap_binary = "/nonexistent/bin/colmap";
  try {
    EstimateProjectPoses(project.path(), options);
    FAIL() << "expected UserError";
  } catch (const UserError& e) {
    ExpectContains(e.what(), "COLMAP executable not found");
    ExpectContains(e.what(), "apt-get install colmap");
  }
  EXPECT_FALSE(fs::exists(project / "poses" / "transforms.json"));
}

TEST(ColmapRunner, ProjectWithoutFramesIsAClearError) {
  testing::TempDir project;
  try {
    EstimateProjectPoses(project.path(), PoseStageOptions{});
    FAIL() << "expected UserError";
  } catch (const UserError& e) {
    ExpectContains(e.what(), "no frames to pose");
  }
}

TEST(ColmapRunner, UnregistrableFramesFailWithCountAndAdvice) {
  testing::TempDir project;
  WriteNoiseFrames(project / "frames", 3);
  PoseStageOptions options;
  options.colmap.num_threads = 2;
  // COLMAP's own log, parsed while it runs: the last state of each step's progress line.
  std::map<std::string, ProgressState> last;
  const ProgressCallback progress = [&](const ProgressState& s) { last[s.label] = s; };
  try {
    EstimateProjectPoses(project.path(), options, progress);
    FAIL() << "expected UserError";
  } catch (const UserError& e) {
    ExpectContains(e.what(), "of 3 frames registered");
    ExpectContains(e.what(), "more frames");
    ExpectContains(e.what(), "slower camera motion");
    ExpectContains(e.what(), "texture");
  }
  // Both matchers were tried, COLMAP's output went to the log, and no transforms.json was made.
  const Json summary = ReadJsonFile(project / "poses" / "pose_summary.json");
  EXPECT_EQ(summary.at("colmap").at("attempts"), 2);
  EXPECT_EQ(summary.at("colmap").at("success"), false);
  EXPECT_GT(fs::file_size(project / "poses" / "colmap.log"), 0u);
  EXPECT_FALSE(fs::exists(project / "poses" / "transforms.json"));
  ASSERT_TRUE(last.count("COLMAP extract")) << "no extract progress";
  EXPECT_EQ(last["COLMAP extract"].done, 3);
  EXPECT_EQ(last["COLMAP extract"].total, 3);
  EXPECT_TRUE(last["COLMAP extract"].finished);
  ASSERT_TRUE(last.count("COLMAP match (sequential)")) << "no match progress";
  EXPECT_EQ(last["COLMAP match (sequential)"].done, 3);
  EXPECT_EQ(last["COLMAP match (sequential)"].total, 3);
  ASSERT_TRUE(last.count("COLMAP registered"));
  EXPECT_EQ(last["COLMAP registered"].total, 3);
  EXPECT_TRUE(last.count("COLMAP match (exhaustive)"));
}

// The sum of COLMAP's "Features: N" lines in its log (one per extracted image).
int64_t FeaturesInLog(const fs::path& log) {
  std::ifstream in(log);
  std::string line;
  int64_t total = 0;
  while (std::getline(in, line)) {
    const size_t at = line.find("Features:");
    if (at != std::string::npos) total += std::stoll(line.substr(at + 9));
  }
  return total;
}

TEST(ColmapRunnerOptions, MaskDirIsRecordedOnlyWhenSet) {
  ColmapRunnerOptions options;
  EXPECT_FALSE(options.ToJson().contains("mask_dir"));  // older pose records stay unchanged
  options.UpdateFromJson(Json{{"mask_dir", "masks/colmap"}}, "test");
  EXPECT_EQ(options.ToJson().at("mask_dir"), "masks/colmap");
  EXPECT_THROW(options.UpdateFromJson(Json{{"mask_dir", 3}}, "test"), UserError);
}

TEST(ColmapRunner, MasksKeepFeaturesOffTheMaskedPixels) {
  testing::TempDir dir;
  WriteNoiseFrames(dir / "images", 3);
  ColmapRunnerOptions options;
  options.num_threads = 2;
  options.exhaustive_fallback = false;
  RunColmap(dir / "images", {}, dir / "plain", dir / "plain.log", options);
  // COLMAP's naming: the mask of image a.png is a.png.png; black (0) means "no features here".
  fs::create_directories(dir / "masks");
  for (int i = 0; i < 3; ++i) {
    cv::Mat mask(240, 320, CV_8UC1, cv::Scalar(0));
    mask(cv::Rect(0, 0, 80, 240)).setTo(255);  // a quarter of the image is kept
    ASSERT_TRUE(cv::imwrite((dir / "masks" / fmt::format("{:06d}.png.png", i)).string(), mask));
  }
  options.mask_dir = dir / "masks";
  RunColmap(dir / "images", {}, dir / "masked", dir / "masked.log", options);
  const int64_t all = FeaturesInLog(dir / "plain.log");
  const int64_t kept = FeaturesInLog(dir / "masked.log");
  ASSERT_GT(all, 300) << "the noise frames should give SIFT features";
  EXPECT_LT(kept, all / 2) << "the masks did not reach COLMAP's feature extractor";
  EXPECT_GT(kept, 0);
  // A mask folder that does not exist is named before COLMAP runs.
  options.mask_dir = dir / "no_such_masks";
  try {
    RunColmap(dir / "images", {}, dir / "x", dir / "x.log", options);
    FAIL() << "expected UserError";
  } catch (const UserError& e) {
    ExpectContains(e.what(), "no_such_masks");
    ExpectContains(e.what(), "mask folder not found");
  }
}

TEST(ColmapRunner, TimeoutStopsColmap) {
  testing::TempDir project;
  WriteNoiseFrames(project / "frames", 3);
  PoseStageOptions options;
  options.colmap.timeout_s = 0.05;
  try {
    EstimateProjectPoses(project.path(), options);
    FAIL() << "expected UserError";
  } catch (const UserError& e) {
    ExpectContains(e.what(), "timed out");
  }
}

// A project that already holds transforms.json: pose imports it, COLMAP does not run.
TEST(PoseStage, ImportsKnownPosesFromTheProject) {
  testing::TempDir project;
  WriteNoiseFrames(project / "images", 3);
  Dataset dataset;
  dataset.cameras.push_back(Camera::Pinhole(320, 240, 300, 300, 160, 120));
  for (int i = 0; i < 3; ++i) {
    DatasetFrame frame;
    frame.name = fmt::format("{:06d}", i);
    frame.image_path = project / "images" / fmt::format("{:06d}.png", i);
    frame.cam_from_world = Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.1 * i, 0, 2));
    dataset.frames.push_back(frame);
  }
  WriteTransformsJson(dataset, project / "transforms.json");
  PoseStageOptions options;
  options.colmap.colmap_binary = "/nonexistent/bin/colmap";  // proves COLMAP is not needed
  const PoseStageSummary summary = EstimateProjectPoses(project.path(), options);
  EXPECT_EQ(summary.method, "import");
  EXPECT_EQ(summary.imported_format, "transforms.json");
  EXPECT_EQ(summary.num_frames, 3);
  const Dataset back = LoadDataset(project / "poses" / "transforms.json");
  ASSERT_EQ(back.frames.size(), 3u);
  EXPECT_NEAR(back.frames[2].cam_from_world.translation.x(), 0.2, 1e-9);
  EXPECT_TRUE(fs::exists(project / "poses" / "pose_summary.json"));
}

// A synth-like plant: a video of 5 frames with exact cameras; frame selection kept frames 1 and
// 3. The import keeps only those two, with their own poses and the written frame images.
TEST(PoseStage, ImportKeepsOnlyTheSelectedFramesOfAVideo) {
  testing::TempDir dir;
  const fs::path plant = dir / "plant";
  const fs::path project = dir / "project";
  WriteNoiseFrames(plant / "images", 5);
  WriteNoiseFrames(project / "frames", 0);
  Dataset dataset;
  dataset.cameras.push_back(Camera::Pinhole(320, 240, 300, 300, 160, 120));
  for (int i = 0; i < 5; ++i) {
    DatasetFrame frame;
    frame.name = fmt::format("{:05d}", i);
    frame.image_path = plant / "images" / fmt::format("{:06d}.png", i);
    frame.cam_from_world = Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.1 * i, 0, 2));
    dataset.frames.push_back(frame);
  }
  WriteTransformsJson(dataset, plant / "transforms.json");
  Json selection{{"summary", {{"num_decoded", 5}}}, {"selected", {1, 3}}};
  selection["frames"] = Json::array();
  for (int i = 0; i < 5; ++i) {
    Json f{{"index", i}, {"kept", i == 1 || i == 3}};
    if (i == 1 || i == 3) {
      f["file"] = fmt::format("{:06d}.png", i);
      fs::copy_file(plant / "images" / fmt::format("{:06d}.png", i),
                    project / "frames" / fmt::format("{:06d}.png", i));
    }
    selection["frames"].push_back(f);
  }
  WriteJsonFile(project / "frames" / "selection.json", selection);

  PoseStageOptions options;
  options.known_poses = plant;
  const PoseStageSummary summary = EstimateProjectPoses(project, options);
  EXPECT_TRUE(summary.matched_selection);
  EXPECT_EQ(summary.num_frames, 2);
  const Dataset back = LoadDataset(project / "poses" / "transforms.json");
  ASSERT_EQ(back.frames.size(), 2u);
  EXPECT_NEAR(back.frames[0].cam_from_world.translation.x(), 0.1, 1e-9);
  EXPECT_NEAR(back.frames[1].cam_from_world.translation.x(), 0.3, 1e-9);
  EXPECT_EQ(fs::absolute(back.frames[1].image_path).lexically_normal(),
            fs::absolute(project / "frames" / "000003.png").lexically_normal());

  // Without matching, every known frame is imported.
  options.match_selected_frames = false;
  EXPECT_EQ(EstimateProjectPoses(project, options).num_frames, 5);
}

TEST(PoseStage, ImportsARomiScan) {
  PLANTNERF_SHARED_DATA_OR_SKIP(romi, "romi-arabidopsis-real");
  testing::TempDir project;
  PoseStageOptions options;
  options.known_poses = romi;
  const PoseStageSummary summary = EstimateProjectPoses(project.path(), options);
  EXPECT_EQ(summary.method, "import");
  EXPECT_EQ(summary.imported_format, "romi");
  EXPECT_EQ(summary.num_frames, 60);
  EXPECT_EQ(LoadDataset(project / "poses" / "transforms.json").frames.size(), 60u);
}

TEST(PoseStage, UnknownKnownPosesIsAClearError) {
  testing::TempDir project;
  fs::create_directories(project / "not_a_dataset");
  PoseStageOptions options;
  options.known_poses = project / "not_a_dataset";
  try {
    EstimateProjectPoses(project.path(), options);
    FAIL() << "expected UserError";
  } catch (const UserError& e) {
    ExpectContains(e.what(), "no known poses found");
  }
}

}  // namespace
}  // namespace plantnerf
