// Issue #3 acceptance 3: COLMAP (headless, CPU) on 20 frames of the real ROMI Arabidopsis scan,
// downscaled to 720×540: at least 18 frames register, and after a similarity alignment (Umeyama)
// the recovered camera centres match the shipped COLMAP poses within 2 % of the orbit radius.
// The 20 frames are consecutive scan positions (6° apart, a 114° arc): COLMAP 3.8 registers no
// model at all from every third frame (18° apart) of this dark, low-texture scan, at 720×540 or
// full size, sequential or exhaustive (tried while building this test).
#include <gtest/gtest.h>

#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/geometry/rigid3.h"
#include "core/io/colmap_runner.h"
#include "core/io/dataset.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {
namespace fs = std::filesystem;

TEST(ColmapRomi, TwentyRealFramesRegisterAndMatchTheShippedPoses) {
  PLANTNERF_SHARED_DATA_OR_SKIP(romi, "romi-arabidopsis-real");
  if (!FindColmapBinary("colmap")) GTEST_FAIL() << "colmap is not installed (scripts/setup-deps)";
  testing::TempDir project;
  fs::create_directories(project / "frames");
  for (int i = 0; i < 20; ++i) {
    const std::string name = fmt::format("{:05d}_rgb", i);
    const cv::Mat full = cv::imread((romi / "images" / (name + ".jpg")).string());
    ASSERT_FALSE(full.empty()) << name;
    cv::Mat small;
    cv::resize(full, small, cv::Size(720, 540), 0, 0, cv::INTER_AREA);
    ASSERT_TRUE(cv::imwrite((project / "frames" / (name + ".png")).string(), small));
  }

  PoseStageOptions options;
  options.colmap.num_threads = 2;
  options.colmap.timeout_s = 800;
  const PoseStageSummary summary = EstimateProjectPoses(project.path(), options);
  ASSERT_TRUE(summary.colmap.has_value());
  const ColmapRunSummary& run = *summary.colmap;
  std::printf("%s\n", run.BriefReport().c_str());
  EXPECT_TRUE(run.success);
  EXPECT_GE(run.num_registered, 18);
  EXPECT_LE(run.mean_reprojection_error_px, 2.0);
  EXPECT_GT(run.num_points, 100);
  EXPECT_GT(fs::file_size(project / "poses" / "colmap.log"), 0u);
  EXPECT_TRUE(fs::exists(project / "poses" / "sparse" / "images.txt"));

  // Shipped poses (ROMI metadata, COLMAP on all 60 full-size frames, world in mm).
  const Dataset truth = LoadDataset(romi);
  std::map<std::string, Eigen::Vector3d> true_centres;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < truth.frames.size(); ++i) {
    const Eigen::Vector3d c = CameraCenterInWorld(truth.frames[i].cam_from_world);
    true_centres[truth.frames[i].image_path.stem().string()] = c;
    mean += c;
  }
  mean /= static_cast<double>(truth.frames.size());
  double radius = 0.0;
  for (const auto& [name, c] : true_centres) radius += (c - mean).norm();
  radius /= static_cast<double>(true_centres.size());
  EXPECT_NEAR(radius, 300.0, 10.0);  // the scanner's orbit

  const Dataset recovered = LoadDataset(project / "poses" / "transforms.json");
  ASSERT_EQ(static_cast<int>(recovered.frames.size()), run.num_registered);
  std::vector<Eigen::Vector3d> src, dst;
  for (const auto& frame : recovered.frames) {
    const auto it = true_centres.find(frame.image_path.stem().string());
    ASSERT_NE(it, true_centres.end()) << frame.image_path;
    src.push_back(CameraCenterInWorld(frame.cam_from_world));
    dst.push_back(it->second);
  }
  const auto sim = EstimateSim3Umeyama(src, dst);
  ASSERT_TRUE(sim.has_value());
  double max_error = 0.0, sum_sq = 0.0;
  for (size_t i = 0; i < src.size(); ++i) {
    const double e = ((*sim) * src[i] - dst[i]).norm();
    max_error = std::max(max_error, e);
    sum_sq += e * e;
  }
  std::printf(
      "camera centres after Sim3 alignment: rms %.2f mm, max %.2f mm (orbit radius %.1f "
      "mm, 2%% = %.2f mm), scale %.3f\n",
      std::sqrt(sum_sq / src.size()), max_error, radius, 0.02 * radius, sim->scale);
  EXPECT_LT(max_error, 0.02 * radius);
}

}  // namespace
}  // namespace plantnerf
