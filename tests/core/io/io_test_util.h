// Small synthetic datasets for the io tests (header-only: the folder globs *_test.cc).
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "core/io/dataset.h"
#include "core/io/image.h"

namespace plantnerf::testing {

// cam_from_world for a camera at `centre` looking at `target` with world +z up (OpenCV axes:
// the camera's y points down, i.e. towards −z of the world where possible).
inline Rigid3 LookAt(const Eigen::Vector3d& centre, const Eigen::Vector3d& target,
                     const Eigen::Vector3d& up = Eigen::Vector3d::UnitZ()) {
  const Eigen::Vector3d z = (target - centre).normalized();
  const Eigen::Vector3d x = z.cross(up).normalized();  // right
  const Eigen::Vector3d y = z.cross(x);                 // down
  Eigen::Matrix3d world_from_cam_r;
  world_from_cam_r << x, y, z;
  const Rigid3 world_from_cam(Eigen::Quaterniond(world_from_cam_r), centre);
  return world_from_cam.Inverse();
}

// `n` cameras on a circle of `radius` around `target`, `height` above it, all looking at it.
// One OPENCV camera (distorted) when `distorted`, else PINHOLE. Images named frame_XX.png in
// `image_dir` (not written; call WriteImages).
inline Dataset OrbitDataset(int n, double radius, double height, bool distorted,
                            const std::filesystem::path& image_dir, int width = 32, int height_px = 24) {
  Dataset d;
  d.source_format = "";
  d.units = "unknown";
  d.cameras.push_back(distorted ? Camera::OpenCV(width, height_px, 30, 31, width / 2.0 + 0.3,
                                                 height_px / 2.0 - 0.2, -0.05, 0.01, 0.001, -0.0005)
                                : Camera::Pinhole(width, height_px, 30, 30, width / 2.0, height_px / 2.0));
  const Eigen::Vector3d target(0.5, -0.25, 1.0);
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    DatasetFrame f;
    f.name = "frame_" + std::to_string(10 + i) + ".png";
    f.image_path = image_dir / f.name;
    f.camera_index = 0;
    f.cam_from_world =
        LookAt(target + Eigen::Vector3d(radius * std::cos(a), radius * std::sin(a), height), target);
    d.frames.push_back(f);
  }
  return d;
}

// Writes a grey image of the right size for every frame.
inline void WriteImages(const Dataset& d) {
  for (const auto& f : d.frames) {
    const Camera& c = d.cameras[f.camera_index];
    Image img(c.width, c.height, 3);
    for (size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = static_cast<float>(i % 7) / 7.0f;
    SaveImage(f.image_path, img);
  }
}

// Expects two datasets to describe the same cameras and poses (to `tol`), frame by frame.
inline void ExpectSameGeometry(const Dataset& a, const Dataset& b, double tol = 1e-12) {
  ASSERT_EQ(a.frames.size(), b.frames.size());
  for (size_t i = 0; i < a.frames.size(); ++i) {
    const Camera& ca = a.camera(i);
    const Camera& cb = b.camera(i);
    EXPECT_EQ(ca.model, cb.model) << i;
    EXPECT_EQ(ca.width, cb.width) << i;
    EXPECT_EQ(ca.height, cb.height) << i;
    for (auto [x, y] : {std::pair{ca.fx, cb.fx}, {ca.fy, cb.fy}, {ca.cx, cb.cx}, {ca.cy, cb.cy},
                        {ca.k1, cb.k1}, {ca.k2, cb.k2}, {ca.p1, cb.p1}, {ca.p2, cb.p2}}) {
      EXPECT_NEAR(x, y, tol * (1 + std::abs(x))) << "frame " << i;
    }
    const Matrix3x4d ma = a.frames[i].cam_from_world.ToMatrix();
    const Matrix3x4d mb = b.frames[i].cam_from_world.ToMatrix();
    EXPECT_LT((ma - mb).cwiseAbs().maxCoeff(), tol * (1 + ma.cwiseAbs().maxCoeff())) << "frame " << i;
  }
}

}  // namespace plantnerf::testing
