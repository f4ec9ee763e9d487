#include "core/geometry/circle_fit.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "tests/testing.h"

namespace plantnerf {
namespace {

TEST(CircleFit, RecoversATiltedCircle) {
  const Eigen::Vector3d centre(375, 375, 80);
  const Eigen::Vector3d normal = Eigen::Vector3d(0.1, -0.2, 1).normalized();
  const Eigen::Vector3d u = normal.unitOrthogonal(), v = normal.cross(u);
  std::mt19937_64 rng(testing::kTestSeed);
  std::normal_distribution<double> noise(0, 0.5);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 60; ++i) {
    const double a = i * 2 * M_PI / 60;
    pts.push_back(centre + 300 * (std::cos(a) * u + std::sin(a) * v) +
                  Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
  }
  const auto c = FitCircle3d(pts);
  ASSERT_TRUE(c.has_value());
  EXPECT_NEAR(c->radius, 300, 0.5);
  EXPECT_LT((c->center - centre).norm(), 0.5);
  EXPECT_GT(std::abs(c->normal.dot(normal)), 0.9999);
  EXPECT_LT(c->rms_radial_residual, 1.0);
}

TEST(CircleFit, PartialArc) {
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 10; ++i) {
    const double a = 0.1 * i;  // a 0.9 rad arc
    pts.emplace_back(2 + 5 * std::cos(a), -1 + 5 * std::sin(a), 3);
  }
  const auto c = FitCircle3d(pts);
  ASSERT_TRUE(c.has_value());
  EXPECT_NEAR(c->radius, 5, 1e-9);
  EXPECT_TRUE(c->center.isApprox(Eigen::Vector3d(2, -1, 3), 1e-9));
}

TEST(CircleFit, RejectsDegenerateInput) {
  EXPECT_FALSE(FitCircle3d({{0, 0, 0}, {1, 1, 1}}).has_value());
  EXPECT_FALSE(FitCircle3d({{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {3, 3, 3}}).has_value());
}

}  // namespace
}  // namespace plantnerf
