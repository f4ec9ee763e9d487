#include "core/geometry/camera.h"

#include <gtest/gtest.h>

#include <random>

#include "tests/testing.h"

namespace plantnerf {
namespace {

// Fox-like OPENCV camera (instant-ngp fox transforms.json values, rounded).
Camera FoxLikeCamera() {
  return Camera::OpenCV(1080, 1920, 1375.5, 1374.3, 554.6, 965.7, 0.0225, -0.0153, 0.00013,
                        -0.00048);
}

// ROMI-like strong-ish distortion.
Camera StrongCamera() {
  return Camera::OpenCV(1440, 1080, 1100, 1105, 720.5, 539.2, -0.12, 0.03, 0.001, -0.002);
}

TEST(Camera, ModelNamesRoundTrip) {
  for (CameraModel m : {CameraModel::kPinhole, CameraModel::kOpenCV}) {
    EXPECT_EQ(CameraModelFromName(CameraModelName(m)), m);
  }
  EXPECT_FALSE(CameraModelFromName("FISHEYE").has_value());
}

TEST(Camera, PinholeProjectsLikeK) {
  const Camera cam = Camera::Pinhole(640, 480, 500, 510, 320, 240);
  const Eigen::Vector2d p = cam.Project(Eigen::Vector3d(0.2, -0.1, 2.0));
  EXPECT_NEAR(p.x(), 500 * 0.1 + 320, 1e-12);
  EXPECT_NEAR(p.y(), 510 * -0.05 + 240, 1e-12);
  // The principal point sees the optical axis.
  EXPECT_TRUE(cam.Unproject({320, 240}).isApprox(Eigen::Vector3d(0, 0, 1)));
}

TEST(Camera, PixelCentreConventionIsCorner) {
  // A 2x2 image with cx=cy=1: the image centre (1,1) is the corner shared by the 4 pixels; the
  // centre of pixel (0,0) is (0.5,0.5) and looks up-left (x<0, y<0).
  const Camera cam = Camera::Pinhole(2, 2, 1, 1, 1, 1);
  const Eigen::Vector3d d = cam.Unproject({0.5, 0.5});
  EXPECT_LT(d.x(), 0);
  EXPECT_LT(d.y(), 0);
  EXPECT_DOUBLE_EQ(d.z(), 1.0);
}

void ExpectRoundTrips(const Camera& cam) {
  std::mt19937_64 rng(testing::kTestSeed);
  std::uniform_real_distribution<double> u(0.0, cam.width), v(0.0, cam.height);
  std::uniform_real_distribution<double> depth(0.1, 50.0);
  double max_px_err = 0, max_proj_err = 0;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector2d pixel(u(rng), v(rng));
    const Eigen::Vector3d ray = cam.Unproject(pixel);
    EXPECT_DOUBLE_EQ(ray.z(), 1.0);
    const Eigen::Vector2d back = cam.Project(ray * depth(rng));
    max_px_err = std::max(max_px_err, (back - pixel).norm());
    // Project then unproject.
    const Eigen::Vector3d x = ray * 3.0;
    const Eigen::Vector3d again = cam.Unproject(cam.Project(x)) * 3.0;
    max_proj_err = std::max(max_proj_err, (again - x).norm());
  }
  EXPECT_LT(max_px_err, 1e-6);
  EXPECT_LT(max_proj_err, 1e-9);
}

TEST(Camera, ProjectUnprojectRoundTripPinhole) {
  ExpectRoundTrips(Camera::Pinhole(640, 480, 500, 510, 321.3, 239.1));
}
TEST(Camera, ProjectUnprojectRoundTripFoxLike) { ExpectRoundTrips(FoxLikeCamera()); }
TEST(Camera, ProjectUnprojectRoundTripStrongDistortion) { ExpectRoundTrips(StrongCamera()); }

TEST(Camera, DistortUndistortRoundTrip) {
  for (const Camera& cam : {FoxLikeCamera(), StrongCamera()}) {
    // Over the whole image, including corners: undistort(distorted) then distort.
    double max_err_px = 0;
    for (int j = 0; j <= 20; ++j) {
      for (int i = 0; i <= 20; ++i) {
        const Eigen::Vector2d pixel(cam.width * i / 20.0, cam.height * j / 20.0);
        const Eigen::Vector2d xd = cam.PixelToNormalized(pixel);
        ASSERT_TRUE(cam.UndistortConverges(xd)) << pixel.transpose();
        const Eigen::Vector2d xu = cam.Undistort(xd);
        const Eigen::Vector2d redist = cam.NormalizedToPixel(cam.Distort(xu));
        max_err_px = std::max(max_err_px, (redist - pixel).norm());
        // And distort(undistorted) then undistort.
        const Eigen::Vector2d xu2 = cam.Undistort(cam.Distort(xd));
        EXPECT_LT((xu2 - xd).norm() * cam.fx, 1e-6);
      }
    }
    EXPECT_LT(max_err_px, 1e-6);
  }
}

TEST(Camera, DistortionMatchesFormula) {
  const Camera cam = StrongCamera();
  const double x = 0.3, y = -0.2, r2 = x * x + y * y;
  const double radial = 1 + cam.k1 * r2 + cam.k2 * r2 * r2;
  const Eigen::Vector2d d = cam.Distort({x, y});
  EXPECT_NEAR(d.x(), x * radial + 2 * cam.p1 * x * y + cam.p2 * (r2 + 2 * x * x), 1e-15);
  EXPECT_NEAR(d.y(), y * radial + cam.p1 * (r2 + 2 * y * y) + 2 * cam.p2 * x * y, 1e-15);
}

TEST(Camera, ScaledMatchesDownscaledImage) {
  const Camera cam = FoxLikeCamera();
  const Camera half = cam.Scaled(0.5);
  EXPECT_EQ(half.width, 540);
  EXPECT_EQ(half.height, 960);
  // The same 3D point lands at half the (corner-convention) pixel coordinate.
  const Eigen::Vector3d x(0.1, -0.3, 2.0);
  EXPECT_TRUE(half.Project(x).isApprox(cam.Project(x) * 0.5, 1e-12));
  EXPECT_EQ(half.k1, cam.k1);
  const Camera third = cam.Scaled(1.0 / 3.0);
  EXPECT_EQ(third.width, ScaledSize(1080, 1.0 / 3.0));
  EXPECT_EQ(third.width, 360);
  EXPECT_EQ(third.height, 640);
}

TEST(Camera, IsValidRejectsBadIntrinsics) {
  std::string error;
  EXPECT_TRUE(FoxLikeCamera().IsValid(&error)) << error;
  Camera c = FoxLikeCamera();
  c.fx = 0;
  EXPECT_FALSE(c.IsValid(&error));
  EXPECT_NE(error.find("focal"), std::string::npos);
  c = FoxLikeCamera();
  c.width = -3;
  EXPECT_FALSE(c.IsValid(&error));
  EXPECT_NE(error.find("size"), std::string::npos);
  c = FoxLikeCamera();
  c.k1 = std::nan("");
  EXPECT_FALSE(c.IsValid(&error));
  c = Camera::Pinhole(10, 10, 5, 5, 5, 5);
  c.k1 = 0.1;
  EXPECT_FALSE(c.IsValid(&error));
  EXPECT_FALSE(c.HasDistortion());
}

}  // namespace
}  // namespace plantnerf
