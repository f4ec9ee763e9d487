#include "core/io/dataset.h"

#include <gtest/gtest.h>

#include "core/io/colmap_model.h"
#include "core/io/transforms_json.h"
#include "tests/core/io/io_test_util.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {
namespace fs = std::filesystem;
using testing::TempDir;

TEST(Dataset, DefaultOptionsAreValid) {
  std::string error;
  EXPECT_TRUE(LoadDatasetOptions().IsValid(&error)) << error;
  LoadDatasetOptions o;
  o.bounds_trim_fraction = 0.7;
  EXPECT_FALSE(o.IsValid(&error));
}

TEST(Dataset, DetectsLayouts) {
  TempDir tmp;
  const Dataset d = testing::OrbitDataset(4, 2, 0.5, false, tmp / "scene/images");
  testing::WriteImages(d);
  WriteTransformsJson(d, tmp / "scene/transforms.json");
  WriteColmapModelText(ColmapFromDataset(d, tmp / "scene/images"), tmp / "scene/sparse/0");
  WriteColmapModelBinary(ColmapFromDataset(d, tmp / "scene/images"), tmp / "colmap_only/sparse");
  fs::path resolved;
  EXPECT_EQ(DetectDatasetFormat(tmp / "scene", &resolved), "transforms.json");
  EXPECT_EQ(resolved, tmp / "scene/transforms.json");
  EXPECT_EQ(DetectDatasetFormat(tmp / "scene/transforms.json"), "transforms.json");
  EXPECT_EQ(DetectDatasetFormat(tmp / "scene/sparse/0"), "colmap");
  EXPECT_EQ(DetectDatasetFormat(tmp / "colmap_only", &resolved), "colmap");
  EXPECT_EQ(resolved, tmp / "colmap_only/sparse");
  EXPECT_EQ(DetectDatasetFormat(tmp / "scene/images"), "");
  // sparse/0 below a folder: images found in <root>/images.
  fs::remove(tmp / "scene/transforms.json");
  const Dataset from_colmap = LoadDataset(tmp / "scene");
  EXPECT_EQ(from_colmap.source_format, "colmap");
  EXPECT_EQ(from_colmap.frames[0].image_path, (tmp / "scene/images/frame_10.png"));
}

TEST(Dataset, BoundsFromCamerasContainTheLookAtPoint) {
  TempDir tmp;
  const Dataset d = testing::OrbitDataset(12, 3.0, 1.0, false, tmp / "images");
  const LookAtSummary look = ComputeLookAt(d);
  ASSERT_TRUE(look.ok);
  EXPECT_TRUE(look.point.isApprox(Eigen::Vector3d(0.5, -0.25, 1.0), 1e-9));
  EXPECT_NEAR(look.mean_distance, std::sqrt(10.0), 1e-9);
  const AlignedBox box = ComputeSceneBounds(d);
  EXPECT_TRUE(box.Contains(look.point));
  EXPECT_TRUE(box.Center().isApprox(look.point, 1e-9));
  // Every camera sits outside the box.
  for (const auto& c : d.CameraCentersInWorld()) EXPECT_FALSE(box.Contains(c));
}

TEST(Dataset, BoundsFromPointsAreTrimmed) {
  TempDir tmp;
  Dataset d = testing::OrbitDataset(4, 3.0, 1.0, false, tmp / "images");
  for (int i = 0; i <= 1000; ++i) d.points_in_world.emplace_back(i / 1000.0, 2 * i / 1000.0, -i / 1000.0);
  d.points_in_world.emplace_back(1e6, 1e6, 1e6);  // an outlier
  LoadDatasetOptions o;
  o.bounds_margin = 0;
  const AlignedBox box = ComputeSceneBounds(d, o);
  EXPECT_NEAR(box.max.x(), 0.99, 0.002);
  EXPECT_NEAR(box.min.x(), 0.01, 0.002);
  EXPECT_NEAR(box.max.y(), 1.98, 0.004);
  EXPECT_LT(box.max.z(), 0.0);
}

// Acceptance: all fox cameras look at a common region.
TEST(Dataset, FoxCamerasLookAtACommonRegion) {
  PLANTNERF_SHARED_DATA_OR_SKIP(fox, "instant-ngp-fox");
  const Dataset d = LoadDataset(fox);
  ASSERT_EQ(d.frames.size(), 67u);
  EXPECT_EQ(d.source_format, "transforms.json");
  const LookAtSummary look = ComputeLookAt(d);
  ASSERT_TRUE(look.ok);
  EXPECT_GT(look.mean_distance, 0);
  // Every optical axis passes within a small distance of the look-at point (relative to how far
  // the cameras are), and the point is in front of every camera, inside the scene bounds.
  for (const auto& f : d.frames) {
    const Eigen::Vector3d c = CameraCenterInWorld(f.cam_from_world);
    const Eigen::Vector3d dir = ViewingDirectionInWorld(f.cam_from_world);
    EXPECT_LT(DistancePointToLine(look.point, c, dir), 0.3 * look.mean_distance) << f.name;
    EXPECT_GT((look.point - c).dot(dir), 0.5 * look.mean_distance) << f.name;
    // The look-at point projects inside every image.
    const Eigen::Vector2d px = d.camera(0).Project(f.cam_from_world * look.point);
    EXPECT_GT(px.x(), 0);
    EXPECT_LT(px.x(), d.camera(0).width);
    EXPECT_GT(px.y(), 0);
    EXPECT_LT(px.y(), d.camera(0).height);
  }
  EXPECT_LT(look.rms_axis_distance, 0.2 * look.mean_distance);
  EXPECT_TRUE(d.bounds.Contains(look.point));
}

TEST(Dataset, CheckAllImageSizes) {
  TempDir tmp;
  Dataset d = testing::OrbitDataset(3, 2, 0.5, false, tmp / "images");
  testing::WriteImages(d);
  SaveImage(d.frames[2].image_path, Image(5, 5, 3));  // the last one is wrong
  LoadDatasetOptions o;
  EXPECT_NO_THROW(CheckDataset(d, o, "x"));  // first image only by default
  o.check_all_image_sizes = true;
  EXPECT_THROW(CheckDataset(d, o, "x"), UserError);
}

}  // namespace
}  // namespace plantnerf
