#include "core/io/colmap_model.h"

#include <gtest/gtest.h>

#include <random>

#include "core/io/transforms_json.h"
#include "tests/core/io/io_test_util.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {
namespace fs = std::filesystem;
using testing::TempDir;

// A model with every kind of field: several camera models, observations with and without 3D
// points, tracks, awkward doubles (not representable in short decimal form).
ColmapModel RichModel() {
  std::mt19937_64 rng(testing::kTestSeed);
  std::normal_distribution<double> n(0, 1);
  ColmapModel m;
  m.cameras[1] = {1, "OPENCV", 640, 480, {501.123456789, 502.987654321, 320.5, 239.25, -0.1234567890123, 0.0123, 1e-4, -2e-4}};
  m.cameras[3] = {3, "SIMPLE_RADIAL", 320, 240, {250.0 / 3.0, 160.0, 120.0, 0.01 / 3.0}};
  m.cameras[7] = {7, "PINHOLE", 100, 50, {90.1, 90.2, 50.0, 25.0}};
  for (uint32_t id : {2u, 5u, 9u}) {
    ColmapImage im;
    im.image_id = id;
    Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
    q.normalize();
    im.qvec = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
    im.tvec = Eigen::Vector3d(n(rng), n(rng), n(rng)) * 3.0;
    im.camera_id = id == 2 ? 1 : id == 5 ? 3 : 7;
    im.name = "sub dir/img_" + std::to_string(id) + ".jpg";
    for (int k = 0; k < 4; ++k) im.points2D.push_back({n(rng) * 100, n(rng) * 100, k % 2 ? -1 : int64_t(k + 1)});
    m.images[id] = im;
  }
  m.images[9].points2D.clear();  // an image without observations (empty POINTS2D line)
  for (uint64_t id = 1; id <= 4; ++id) {
    ColmapPoint3D p;
    p.point3D_id = id;
    p.xyz = Eigen::Vector3d(n(rng), n(rng), n(rng));
    p.rgb << uint8_t(id * 10), uint8_t(255), uint8_t(0);
    p.error = 0.1 * id / 3.0;
    p.track = {{2, static_cast<uint32_t>(id - 1)}, {5, 0}};
    m.points3D[id] = p;
  }
  return m;
}

TEST(ColmapModel, ModelTables) {
  EXPECT_EQ(ColmapNumParams("OPENCV"), 8);
  EXPECT_EQ(ColmapNumParams("SIMPLE_PINHOLE"), 3);
  EXPECT_EQ(ColmapNumParams("THIN_PRISM_FISHEYE"), 12);
  EXPECT_EQ(ColmapNumParams("NOPE"), -1);
  for (int id = 0; id <= 10; ++id) EXPECT_EQ(ColmapModelIdFromName(ColmapModelNameFromId(id)), id);
}

TEST(ColmapModel, TextRoundTripIsLossless) {
  TempDir tmp;
  const ColmapModel m = RichModel();
  WriteColmapModelText(m, tmp / "model");
  const ColmapModel back = ReadColmapModelText(tmp / "model");
  EXPECT_TRUE(back == m);
  WriteColmapModelText(back, tmp / "model2");
  EXPECT_TRUE(ReadColmapModelText(tmp / "model2") == m);
}

TEST(ColmapModel, BinaryRoundTripIsLossless) {
  TempDir tmp;
  const ColmapModel m = RichModel();
  WriteColmapModelBinary(m, tmp / "model");
  const ColmapModel back = ReadColmapModelBinary(tmp / "model");
  EXPECT_TRUE(back == m);
  EXPECT_TRUE(ReadColmapModel(tmp / "model") == m);  // auto-detects .bin
}

TEST(ColmapModel, TextAndBinaryAgree) {
  TempDir tmp;
  const ColmapModel m = RichModel();
  WriteColmapModelText(m, tmp / "t");
  WriteColmapModelBinary(ReadColmapModelText(tmp / "t"), tmp / "b");
  EXPECT_TRUE(ReadColmapModelBinary(tmp / "b") == m);
}

TEST(ColmapModel, CameraModelMapping) {
  const Camera sp = CameraFromColmap({1, "SIMPLE_PINHOLE", 10, 20, {5, 4, 3}}, "x");
  EXPECT_EQ(sp.model, CameraModel::kPinhole);
  EXPECT_EQ(sp.fy, 5);
  const Camera sr = CameraFromColmap({1, "SIMPLE_RADIAL", 10, 20, {5, 4, 3, 0.1}}, "x");
  EXPECT_EQ(sr.model, CameraModel::kOpenCV);
  EXPECT_EQ(sr.k1, 0.1);
  EXPECT_EQ(sr.k2, 0.0);
  const Camera r = CameraFromColmap({1, "RADIAL", 10, 20, {5, 4, 3, 0.1, 0.2}}, "x");
  EXPECT_EQ(r.k2, 0.2);
  const Camera full = CameraFromColmap(
      {1, "FULL_OPENCV", 10, 20, {5, 6, 4, 3, 0.1, 0.2, 0.01, 0.02, 0, 0, 0, 0}}, "x");
  EXPECT_EQ(full.p2, 0.02);
  EXPECT_THROW(CameraFromColmap({1, "FULL_OPENCV", 10, 20, {5, 6, 4, 3, 0.1, 0.2, 0.01, 0.02, 0.3, 0, 0, 0}}, "x"),
               UserError);
  EXPECT_THROW(CameraFromColmap({1, "OPENCV_FISHEYE", 10, 20, {5, 6, 4, 3, 0.1, 0.2, 0.01, 0.02}}, "x"),
               UserError);
  for (const Camera& c : {Camera::Pinhole(10, 20, 5, 6, 4, 3),
                          Camera::OpenCV(10, 20, 5, 6, 4, 3, 0.1, 0.2, 0.01, 0.02)}) {
    EXPECT_EQ(CameraFromColmap(ColmapFromCamera(c, 4), "x"), c);
  }
}

TEST(ColmapModel, DatasetRoundTripThroughTextAndBinary) {
  TempDir tmp;
  const Dataset d = testing::OrbitDataset(8, 3.0, 1.0, /*distorted=*/true, tmp / "images");
  for (const bool binary : {false, true}) {
    const ColmapModel m = ColmapFromDataset(d, tmp / "images");
    const fs::path dir = tmp / (binary ? "bin" : "txt");
    binary ? WriteColmapModelBinary(m, dir) : WriteColmapModelText(m, dir);
    const Dataset back = DatasetFromColmap(ReadColmapModel(dir), tmp / "images", dir.string());
    testing::ExpectSameGeometry(d, back, 1e-15);
    for (size_t i = 0; i < d.frames.size(); ++i) {
      EXPECT_EQ(back.frames[i].name, d.frames[i].name);
      EXPECT_EQ(back.frames[i].image_path, d.frames[i].image_path);
    }
  }
}

// Acceptance: the same cameras written as transforms.json and as a COLMAP model and read back
// through LoadDataset give the same rays.
TEST(ColmapModel, TransformsJsonAndColmapGiveTheSameRays) {
  TempDir tmp;
  Dataset d = testing::OrbitDataset(6, 2.0, 0.7, /*distorted=*/true, tmp / "scene/images");
  testing::WriteImages(d);
  WriteTransformsJson(d, tmp / "scene/transforms.json");
  WriteColmapModelBinary(ColmapFromDataset(d, tmp / "scene/images"), tmp / "scene/sparse/0");
  const Dataset from_json = LoadDataset(tmp / "scene/transforms.json");
  const Dataset from_colmap = LoadDataset(tmp / "scene/sparse/0");
  EXPECT_EQ(from_json.source_format, "transforms.json");
  EXPECT_EQ(from_colmap.source_format, "colmap");
  ASSERT_EQ(from_json.frames.size(), from_colmap.frames.size());
  for (size_t i = 0; i < from_json.frames.size(); ++i) {
    EXPECT_EQ(from_json.frames[i].image_path, from_colmap.frames[i].image_path);
    const auto ra = GenerateRays(from_json.camera(i), from_json.frames[i].cam_from_world, 3);
    const auto rb = GenerateRays(from_colmap.camera(i), from_colmap.frames[i].cam_from_world, 3);
    ASSERT_EQ(ra.size(), rb.size());
    for (size_t k = 0; k < ra.size(); ++k) {
      EXPECT_LT((ra[k].origin - rb[k].origin).norm(), 1e-6f);
      EXPECT_LT((ra[k].direction - rb[k].direction).norm(), 1e-6f);
    }
  }
}

TEST(ColmapModel, ImageNamesWithSpacesAndMissingPoints3D) {
  TempDir tmp;
  ColmapModel m = RichModel();
  m.points3D.clear();
  WriteColmapModelText(m, tmp / "t");
  fs::remove(tmp / "t/points3D.txt");
  const ColmapModel back = ReadColmapModelText(tmp / "t");
  EXPECT_TRUE(back.points3D.empty());
  EXPECT_EQ(back.images.at(2).name, "sub dir/img_2.jpg");
}

}  // namespace
}  // namespace plantnerf
