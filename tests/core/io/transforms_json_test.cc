#include "core/io/transforms_json.h"

#include <gtest/gtest.h>

#include "core/util/file.h"
#include "tests/core/io/io_test_util.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {
namespace fs = std::filesystem;
using testing::TempDir;

TEST(TransformsJson, OpenGlPoseBecomesOpenCvCamFromWorld) {
  // A camera at (0, 0, 5) looking down −z (OpenGL identity rotation): the world origin is in
  // front of it, at camera depth +5 in OpenCV axes, and the world +y is "up" (negative image v).
  TempDir tmp;
  WriteFileAtomic(tmp / "transforms.json", R"({
    "fl_x": 100, "fl_y": 100, "cx": 50, "cy": 40, "w": 100, "h": 80,
    "frames": [{"file_path": "a.png", "transform_matrix":
      [[1,0,0,0],[0,1,0,0],[0,0,1,5],[0,0,0,1]]}]})");
  const Dataset d = ReadTransformsJson(tmp / "transforms.json");
  ASSERT_EQ(d.frames.size(), 1u);
  const Rigid3& cam_from_world = d.frames[0].cam_from_world;
  EXPECT_TRUE((cam_from_world * Eigen::Vector3d::Zero()).isApprox(Eigen::Vector3d(0, 0, 5)));
  const Eigen::Vector2d up = d.cameras[0].Project(cam_from_world * Eigen::Vector3d(0, 1, 0));
  EXPECT_LT(up.y(), 40);
  const Eigen::Vector2d right = d.cameras[0].Project(cam_from_world * Eigen::Vector3d(1, 0, 0));
  EXPECT_GT(right.x(), 50);
  EXPECT_EQ(d.cameras[0].model, CameraModel::kPinhole);
  EXPECT_EQ(d.frames[0].name, "a.png");
  EXPECT_EQ(d.frames[0].image_path, (tmp / "a.png").lexically_normal());
}

TEST(TransformsJson, FocalFromCameraAngleAndSizeFromImage) {
  // NeRF-synthetic style: only camera_angle_x, no w/h, extension-less file paths.
  TempDir tmp;
  Image img(40, 30, 3);
  SaveImage(tmp / "train/r_0.png", img);
  WriteFileAtomic(tmp / "transforms_train.json", R"({
    "camera_angle_x": 0.6911112070083618,
    "frames": [{"file_path": "./train/r_0", "rotation": 0.01,
      "transform_matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,4],[0,0,0,1]]}]})");
  const Dataset d = ReadTransformsJson(tmp / "transforms_train.json");
  const Camera& c = d.cameras[0];
  EXPECT_EQ(c.width, 40);
  EXPECT_EQ(c.height, 30);
  EXPECT_NEAR(c.fx, 0.5 * 40 / std::tan(0.5 * 0.6911112070083618), 1e-9);
  EXPECT_EQ(c.fy, c.fx);
  EXPECT_EQ(c.cx, 20);
  EXPECT_EQ(c.cy, 15);
  EXPECT_EQ(d.frames[0].image_path, (tmp / "train/r_0.png").lexically_normal());
  EXPECT_EQ(d.frames[0].name, "train/r_0");
}

TEST(TransformsJson, PerFrameIntrinsicsOverrideAndShareCameras) {
  TempDir tmp;
  WriteFileAtomic(tmp / "t.json", R"({
    "fl_x": 100, "fl_y": 100, "cx": 50, "cy": 40, "w": 100, "h": 80, "k1": 0.01,
    "frames": [
      {"file_path": "a.png", "transform_matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,5],[0,0,0,1]]},
      {"file_path": "b.png", "fl_x": 120, "transform_matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,5],[0,0,0,1]]},
      {"file_path": "c.png", "transform_matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,6],[0,0,0,1]]}]})");
  const Dataset d = ReadTransformsJson(tmp / "t.json");
  ASSERT_EQ(d.cameras.size(), 2u);
  EXPECT_EQ(d.frames[0].camera_index, 0);
  EXPECT_EQ(d.frames[1].camera_index, 1);
  EXPECT_EQ(d.frames[2].camera_index, 0);
  EXPECT_EQ(d.cameras[1].fx, 120);
  EXPECT_EQ(d.cameras[1].fy, 100);
  EXPECT_EQ(d.cameras[0].model, CameraModel::kOpenCV);
  EXPECT_EQ(d.cameras[0].k1, 0.01);
}

TEST(TransformsJson, ReadWriteReadIsLossless) {
  TempDir tmp;
  for (const bool distorted : {false, true}) {
    Dataset d = testing::OrbitDataset(7, 2.5, 0.5, distorted, tmp / "images");
    d.aabb_scale = 4;
    d.units = "m";
    d.bounds = AlignedBox(Eigen::Vector3d(-1, -2, -3), Eigen::Vector3d(1.0 / 3.0, 2, 3));
    if (distorted) d.cameras.push_back(d.cameras[0].Scaled(0.5)), d.frames[3].camera_index = 1;
    WriteTransformsJson(d, tmp / "transforms.json");
    const Dataset once = ReadTransformsJson(tmp / "transforms.json");
    testing::ExpectSameGeometry(d, once, 1e-14);
    EXPECT_EQ(once.aabb_scale, 4);
    EXPECT_EQ(once.units, "m");
    EXPECT_EQ(once.bounds, d.bounds);
    EXPECT_EQ(once.cameras.size(), d.cameras.size());
    WriteTransformsJson(once, tmp / "again/../transforms2.json");
    const Dataset twice = ReadTransformsJson(tmp / "transforms2.json");
    testing::ExpectSameGeometry(once, twice, 1e-14);
    for (size_t i = 0; i < d.frames.size(); ++i) {
      EXPECT_EQ(twice.frames[i].name, "images/" + d.frames[i].name);
      EXPECT_EQ(twice.frames[i].image_path, d.frames[i].image_path.lexically_normal());
    }
  }
}

TEST(TransformsJson, FoxReadWriteReadIsLossless) {
  PLANTNERF_SHARED_DATA_OR_SKIP(fox, "instant-ngp-fox");
  TempDir tmp;
  const Dataset d = ReadTransformsJson(fox / "transforms.json");
  ASSERT_EQ(d.frames.size(), 67u);
  // Written next to the same images (paths relative to a folder elsewhere), read back.
  WriteTransformsJson(d, tmp / "fox/transforms.json");
  const Dataset back = ReadTransformsJson(tmp / "fox/transforms.json");
  testing::ExpectSameGeometry(d, back, 1e-14);
  for (size_t i = 0; i < d.frames.size(); ++i) {
    EXPECT_EQ(fs::weakly_canonical(back.frames[i].image_path), fs::weakly_canonical(d.frames[i].image_path));
  }
}

TEST(TransformsJson, FoxIntrinsicsAndDistortion) {
  PLANTNERF_SHARED_DATA_OR_SKIP(fox, "instant-ngp-fox");
  const Dataset d = ReadTransformsJson(fox / "transforms.json");
  ASSERT_EQ(d.cameras.size(), 1u);
  const Camera& c = d.cameras[0];
  EXPECT_EQ(c.model, CameraModel::kOpenCV);
  EXPECT_EQ(c.width, 1080);
  EXPECT_EQ(c.height, 1920);
  EXPECT_DOUBLE_EQ(c.fx, 1375.52);
  EXPECT_DOUBLE_EQ(c.k1, 0.0578421);
  EXPECT_TRUE(c.HasDistortion());
  EXPECT_EQ(d.aabb_scale, 4);
  EXPECT_EQ(d.frames[0].name, "images/0001.jpg");
}

}  // namespace
}  // namespace plantnerf
