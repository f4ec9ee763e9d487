// A real plant through the whole product: 12 consecutive frames of the real ROMI Arabidopsis
// scan (720×540, 6° apart) as an image folder, `plantnerf run` with COLMAP poses and automatic
// masks and a short training, then `plantnerf calibrate` on the plant's own held-out rays and
// `plantnerf mesh` with that store. Checks that the masks reach every stage: the masks stage
// segments every frame, training scores plant pixels, the residual file flags plant rays, the
// store is calibrated on them with the background as its own stratum, and the mesh is cut to the
// masks' visual hull. Skipped without ../shared/data.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/util/json.h"
#include "tests/app/run_helpers.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {
namespace fs = std::filesystem;
using namespace testing::run;

TEST(RealPlant, MasksReachPosesTrainingCalibrationAndTheMesh) {
  PLANTNERF_SHARED_DATA_OR_SKIP(romi, "romi-arabidopsis-real");
  testing::TempDir dir;
  const fs::path frames = dir / "frames";
  fs::create_directories(frames);
  for (int i = 0; i < 12; ++i) {
    const std::string name = fmt::format("{:05d}_rgb", i);
    const cv::Mat full = cv::imread((romi / "images" / (name + ".jpg")).string());
    ASSERT_FALSE(full.empty()) << name;
    cv::Mat small;
    cv::resize(full, small, cv::Size(720, 540), 0, 0, cv::INTER_AREA);
    ASSERT_TRUE(cv::imwrite((frames / (name + ".png")).string(), small));
  }
  const fs::path preset = WriteTinyPreset(dir.path());
  const fs::path p = dir / "plant";
  auto r = testing::RunPlantnerf(fmt::format("run {} -o {} --preset {} --n 12 --iters 60 --holdout-every 4 "
                                             "--K 2 --guide-passes 2 --guide-size 8 --threads 2",
                                             frames.string(), p.string(), preset.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;

  // Poses from COLMAP, masks from the automatic segmentation for every posed frame.
  const Json poses = ReadJsonFile(p / "poses/pose_summary.json");
  EXPECT_EQ(poses["method"], "colmap");
  const int posed = poses["num_frames"].get<int>();
  EXPECT_GE(posed, 10) << poses.dump(2);
  const Json masks = ReadJsonFile(p / "masks/masks.json");
  EXPECT_EQ(masks["num_auto"].get<int>(), posed) << masks.dump(2);
  // Training: the automatic downscale, and the plant pixels scored on their own.
  EXPECT_NE(r.output.find("downscale 2 picked for 720 px images"), std::string::npos) << r.output;
  const Json train = ReadJsonFile(p / "model/train_summary.json");
  ASSERT_TRUE(train["heldout_psnr_plant"].is_number()) << train.dump(2);
  EXPECT_TRUE(std::isfinite(train["heldout_psnr_plant"].get<double>()));
  // Uncertainty: the residual file flags the plant rays.
  const Json maps = ReadJsonFile(p / "maps/uncertainty.json");
  ASSERT_TRUE(maps.contains("residual_plant_rays")) << maps.dump(2);
  EXPECT_GT(maps["residual_plant_rays"].get<int64_t>(), 0);

  // Calibration on the plant's own held-out rays: plant rays, background as a stratum.
  const fs::path cal = dir / "cal";
  r = testing::RunPlantnerf(fmt::format("calibrate --plants {} -o {}", p.string(), cal.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json store = ReadJsonFile(cal / "calibration.json");
  EXPECT_EQ(store["stratum"], "plant") << store.dump(2);
  ASSERT_TRUE(store["strata"].is_array());
  bool has_background = false;
  for (const Json& s : store["strata"]) has_background |= s.value("name", "") == "background";
  EXPECT_TRUE(has_background) << store.dump(2);

  // The mesh: cut to the masks' visual hull, at a voxel from the pixel footprint.
  r = testing::RunPlantnerf(fmt::format("--threads 2 mesh {} --cal {} --passes 2", p.string(), cal.string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json traits = ReadJsonFile(p / "mesh/traits.json");
  EXPECT_EQ(traits["box_source"], "visual_hull") << traits.dump(2);
  EXPECT_GT(traits["voxel_size"].get<double>(), 0.0);
  EXPECT_TRUE(traits.contains("vertices_outside_masks_fraction"));
  EXPECT_TRUE(std::isfinite(traits["q_hat"].is_number() ? traits["q_hat"].get<double>() : NAN))
      << traits["q_hat"];
}

}  // namespace
}  // namespace plantnerf
