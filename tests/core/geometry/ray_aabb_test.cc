#include <gtest/gtest.h>

#include "core/geometry/aabb.h"
#include "core/geometry/ray.h"

namespace plantnerf {
namespace {

TEST(Ray, PixelRayThroughPrincipalPointIsOpticalAxis) {
  const Camera cam = Camera::OpenCV(200, 100, 150, 150, 100, 50, -0.1, 0.01, 0.001, 0.002);
  const Rigid3 cam_from_world(Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitY())),
                              Eigen::Vector3d(0.1, 0.2, 3));
  const Ray ray = PixelRay(cam, cam_from_world, 100, 50);
  EXPECT_TRUE(ray.origin.cast<double>().isApprox(CameraCenterInWorld(cam_from_world), 1e-6));
  EXPECT_TRUE(ray.direction.cast<double>().isApprox(ViewingDirectionInWorld(cam_from_world), 1e-6));
  EXPECT_NEAR(ray.direction.norm(), 1.0f, 1e-6f);
}

TEST(Ray, PixelRayReprojectsToItsPixel) {
  const Camera cam = Camera::OpenCV(200, 100, 150, 160, 99, 51, -0.1, 0.01, 0.001, 0.002);
  const Rigid3 cam_from_world(Eigen::Quaterniond(Eigen::AngleAxisd(-0.3, Eigen::Vector3d(1, 1, 0).normalized())),
                              Eigen::Vector3d(0.4, -0.2, 2));
  for (double u : {0.5, 37.2, 199.5}) {
    for (double v : {0.5, 60.1, 99.5}) {
      const Ray ray = PixelRay(cam, cam_from_world, u, v);
      const Eigen::Vector3d x_in_world = ray.At(2.5f).cast<double>();
      const Eigen::Vector2d back = cam.Project(cam_from_world * x_in_world);
      EXPECT_NEAR(back.x(), u, 1e-3);
      EXPECT_NEAR(back.y(), v, 1e-3);
    }
  }
}

TEST(Ray, GenerateRaysRowMajorPixelCentres) {
  const Camera cam = Camera::Pinhole(5, 3, 4, 4, 2.5, 1.5);
  const Rigid3 cam_from_world;
  const auto rays = GenerateRays(cam, cam_from_world);
  ASSERT_EQ(rays.size(), 15u);
  // Index 7 = row 1, col 2: the centre pixel looks straight ahead.
  EXPECT_TRUE(rays[7].direction.isApprox(Eigen::Vector3f::UnitZ()));
  EXPECT_LT(rays[0].direction.x(), 0);  // top-left looks left and up
  EXPECT_LT(rays[0].direction.y(), 0);
  const auto strided = GenerateRays(cam, cam_from_world, 2);
  ASSERT_EQ(strided.size(), 6u);  // cols 0,2,4 × rows 0,2
  EXPECT_TRUE(strided[1].direction.isApprox(rays[2].direction));
  EXPECT_TRUE(strided[3].direction.isApprox(rays[10].direction));
}

TEST(Ray, DirectionTableMatchesPixelRay) {
  const Camera cam = Camera::OpenCV(40, 30, 35, 36, 20.3, 14.8, -0.2, 0.05, 0.001, -0.001);
  const auto table = CachedPixelDirections(cam);
  EXPECT_EQ(table.get(), CachedPixelDirections(cam).get());  // cached
  const Rigid3 cam_from_world(Eigen::Quaterniond(Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitX())),
                              Eigen::Vector3d(1, 2, 3));
  const Rigid3 world_from_cam = cam_from_world.Inverse();
  const auto rays = GenerateRays(cam, cam_from_world);
  for (int row = 0; row < cam.height; ++row) {
    for (int col = 0; col < cam.width; ++col) {
      const Ray r = table->WorldRay(world_from_cam, col, row);
      const Ray& ref = rays[row * cam.width + col];
      EXPECT_LT((r.direction - ref.direction).norm(), 1e-6f);
      EXPECT_LT((r.origin - ref.origin).norm(), 1e-5f);
    }
  }
}

TEST(Aabb, RayHitsAndMisses) {
  const AlignedBox box({-1, -1, -1}, {1, 1, 1});
  float t0, t1;
  Ray ray;
  ray.origin = {0, 0, -5};
  ray.direction = {0, 0, 1};
  ASSERT_TRUE(IntersectRayAabb(ray, box, &t0, &t1));
  EXPECT_FLOAT_EQ(t0, 4);
  EXPECT_FLOAT_EQ(t1, 6);
  ray.origin = {0, 0, 0};  // inside
  ASSERT_TRUE(IntersectRayAabb(ray, box, &t0, &t1));
  EXPECT_FLOAT_EQ(t0, 0);
  EXPECT_FLOAT_EQ(t1, 1);
  ray.origin = {0, 0, 5};  // box behind
  EXPECT_FALSE(IntersectRayAabb(ray, box, &t0, &t1));
  ray.origin = {2, 0, -5};  // parallel, outside slab
  EXPECT_FALSE(IntersectRayAabb(ray, box, &t0, &t1));
  ray.origin = {1, 0, -5};  // on the slab boundary, zero x direction
  EXPECT_TRUE(IntersectRayAabb(ray, box, &t0, &t1));
  ray.origin = {-5, -5, -5};
  ray.direction = Eigen::Vector3f(1, 1, 1).normalized();
  ASSERT_TRUE(IntersectRayAabb(ray, box, &t0, &t1));
  EXPECT_NEAR(t0, 4 * std::sqrt(3.0f), 1e-4);
  EXPECT_FALSE(IntersectRayAabb(ray, AlignedBox(), &t0, &t1));  // empty box
}

TEST(Aabb, BoxHelpers) {
  AlignedBox box;
  EXPECT_TRUE(box.IsEmpty());
  box.Extend(Eigen::Vector3d(1, 2, 3));
  box.Extend(Eigen::Vector3d(-1, 0, 5));
  EXPECT_FALSE(box.IsEmpty());
  EXPECT_TRUE(box.Center().isApprox(Eigen::Vector3d(0, 1, 4)));
  EXPECT_TRUE(box.Scaled(2).Size().isApprox(Eigen::Vector3d(4, 4, 4)));
  EXPECT_TRUE(box.Contains(Eigen::Vector3d(0, 1, 4)));
  EXPECT_FALSE(box.Contains(Eigen::Vector3d(0, 3, 4)));
}

TEST(RayBundle, CamerasOnACircleLookAtTheCentre) {
  std::vector<Eigen::Vector3d> origins, dirs;
  const Eigen::Vector3d target(1, 2, 3);
  for (int i = 0; i < 12; ++i) {
    const double a = i * 2 * M_PI / 12;
    const Eigen::Vector3d c = target + Eigen::Vector3d(5 * std::cos(a), 5 * std::sin(a), 1.0);
    origins.push_back(c);
    dirs.push_back(target - c);
  }
  const auto fit = ClosestPointToLines(origins, dirs);
  ASSERT_TRUE(fit.has_value());
  EXPECT_TRUE(fit->point.isApprox(target, 1e-9));
  EXPECT_LT(fit->max_distance, 1e-9);
  // Parallel lines: undetermined.
  EXPECT_FALSE(ClosestPointToLines({{0, 0, 0}, {1, 0, 0}}, {{0, 0, 1}, {0, 0, 1}}).has_value());
}

}  // namespace
}  // namespace plantnerf
