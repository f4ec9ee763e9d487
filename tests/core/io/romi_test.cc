#include "core/io/romi.h"

#include <gtest/gtest.h>

#include "core/geometry/circle_fit.h"
#include "core/io/image.h"
#include "core/util/file.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {
namespace fs = std::filesystem;
using testing::TempDir;

TEST(Romi, RealScanIsAMillimetreCircleOfRadius300) {
  PLANTNERF_SHARED_DATA_OR_SKIP(dir, "romi-arabidopsis-real");
  const Dataset d = LoadDataset(dir);
  EXPECT_EQ(d.source_format, "romi");
  EXPECT_EQ(d.units, "mm");
  ASSERT_EQ(d.frames.size(), 60u);
  ASSERT_EQ(d.cameras.size(), 1u);
  EXPECT_EQ(d.cameras[0].model, CameraModel::kOpenCV);
  EXPECT_EQ(d.cameras[0].width, 1440);
  EXPECT_EQ(d.cameras[0].height, 1080);
  EXPECT_EQ(d.frames[0].name, "00000_rgb");
  EXPECT_EQ(d.frames[0].image_path, dir / "images/00000_rgb.jpg");
  const auto circle = FitCircle3d(d.CameraCentersInWorld());
  ASSERT_TRUE(circle.has_value());
  EXPECT_NEAR(circle->radius, 300, 5);
  EXPECT_NEAR(circle->center.x(), 375, 5);
  EXPECT_NEAR(circle->center.y(), 375, 5);
  // The bounds are the plant box from metadata/images.json.
  EXPECT_EQ(d.bounds.min, Eigen::Vector3d(340, 330, -180));
  EXPECT_EQ(d.bounds.max, Eigen::Vector3d(440, 410, 105));
}

TEST(Romi, VirtualScanHas18RgbViews) {
  PLANTNERF_SHARED_DATA_OR_SKIP(dir, "romi-arabidopsis-virtual");
  const Dataset d = LoadDataset(dir);
  ASSERT_EQ(d.frames.size(), 18u);
  EXPECT_EQ(d.units, "unknown");
  for (const auto& f : d.frames) {
    EXPECT_NE(f.name.find("_rgb"), std::string::npos) << f.name;
    EXPECT_EQ(f.image_path.extension(), ".png");
  }
  EXPECT_EQ(d.cameras[0].width, 896);
  // The masks are frames of their own channel.
  LoadDatasetOptions o;
  o.romi_channel = "leaf";
  const Dataset leaf = LoadDataset(dir, o);
  ASSERT_EQ(leaf.frames.size(), 18u);
  EXPECT_EQ(leaf.frames[3].cam_from_world.ToMatrix(), d.frames[3].cam_from_world.ToMatrix());
  const auto circle = FitCircle3d(d.CameraCentersInWorld());
  ASSERT_TRUE(circle.has_value());
  EXPECT_NEAR(circle->radius, 75, 1);
}

TEST(Romi, MinimalSyntheticScan) {
  TempDir tmp;
  for (int i = 0; i < 2; ++i) {
    const std::string id = fmt::format("0000{}_rgb", i);
    WriteFileAtomic(tmp / "scan/metadata/images" / (id + ".json"), fmt::format(R"({{
      "channel": "rgb",
      "camera": {{"camera_model": {{"model": "SIMPLE_RADIAL", "width": 8, "height": 6,
                                   "params": [10, 4, 3, 0.01]}},
                 "rotmat": [[1,0,0],[0,1,0],[0,0,1]], "tvec": [{}, 0, 5]}}}})", i));
    SaveImage(tmp / "scan/images" / (id + ".png"), Image(8, 6, 3));
  }
  const Dataset d = LoadDataset(tmp / "scan");
  ASSERT_EQ(d.frames.size(), 2u);
  EXPECT_EQ(d.cameras.size(), 1u);
  EXPECT_EQ(d.cameras[0].k1, 0.01);
  EXPECT_EQ(d.frames[1].cam_from_world.translation, Eigen::Vector3d(1, 0, 5));
  EXPECT_FALSE(d.bounds.IsEmpty());
}

}  // namespace
}  // namespace plantnerf
