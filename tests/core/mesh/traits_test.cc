// Convex hull (cube, sphere, degenerate input) and traits (height, hull volume, area, up axis).
#include "core/mesh/traits.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/mesh/convex_hull.h"
#include "core/mesh/marching_cubes.h"
#include "core/mesh/mesh_topology.h"
#include "core/util/rng.h"
#include "tests/testing.h"

namespace plantnerf::mesh {
namespace {

TEST(ConvexHull, CubeWithInteriorPoints) {
  std::vector<Eigen::Vector3f> points;
  for (int c = 0; c < 8; ++c) points.emplace_back(2.0f * (c & 1), 2.0f * ((c >> 1) & 1), 2.0f * ((c >> 2) & 1));
  Rng rng(testing::kTestSeed);
  for (int i = 0; i < 500; ++i) points.emplace_back(2 * rng.Uniform(), 2 * rng.Uniform(), 2 * rng.Uniform());
  const TriangleMesh hull = ConvexHull(points);
  EXPECT_NEAR(hull.Volume(), 8.0, 1e-5);
  EXPECT_NEAR(hull.Area(), 24.0, 1e-4);
  const EdgeReport report = AnalyzeEdges(hull);
  EXPECT_TRUE(report.Watertight());
  EXPECT_TRUE(report.ConsistentlyWound());
}

TEST(ConvexHull, SphereSamplesApproachTheBall) {
  Rng rng(testing::kTestSeed + 1);
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < 4000; ++i) {
    Eigen::Vector3f d(rng.Normal(), rng.Normal(), rng.Normal());
    points.push_back(1.5f * d.normalized() + Eigen::Vector3f(3, -1, 2));
    points.push_back(1.0f * rng.Uniform() * d.normalized() + Eigen::Vector3f(3, -1, 2));
  }
  const TriangleMesh hull = ConvexHull(points);
  const double ball = 4.0 / 3.0 * M_PI * 1.5 * 1.5 * 1.5;
  EXPECT_LT(hull.Volume(), ball);
  EXPECT_GT(hull.Volume(), 0.98 * ball);
  EXPECT_TRUE(AnalyzeEdges(hull).Watertight());
  EXPECT_TRUE(AnalyzeEdges(hull).ConsistentlyWound());
}

TEST(ConvexHull, DegenerateInputGivesEmptyHull) {
  EXPECT_EQ(ConvexHull({}).NumFaces(), 0u);
  EXPECT_EQ(ConvexHull({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}).NumFaces(), 0u);
  std::vector<Eigen::Vector3f> flat;
  for (int i = 0; i < 50; ++i) flat.emplace_back(i % 7, i / 7, 0.0f);
  EXPECT_EQ(ConvexHull(flat).Volume(), 0.0);
}

TEST(Traits, UpAxisFromOrbit) {
  std::vector<Eigen::Vector3d> centers, ups;
  const Eigen::Vector3d up = Eigen::Vector3d(0.2, -1.0, 0.1).normalized();
  const Eigen::Vector3d a = up.unitOrthogonal(), b = up.cross(a);
  for (int i = 0; i < 24; ++i) {
    const double t = 2 * M_PI * i / 24;
    centers.push_back(5.0 * (std::cos(t) * a + std::sin(t) * b) + 2.0 * up);
    ups.push_back((up + 0.3 * (std::cos(t) * a)).normalized());  // tilted, but on the up side
  }
  const UpAxis est = EstimateUpAxis(centers, ups);
  EXPECT_EQ(est.source, "camera orbit normal");
  EXPECT_GT(est.up_in_world.dot(up), 0.9999);
  // Flipped camera up vectors flip the sign.
  for (auto& u : ups) u = -u;
  EXPECT_LT(EstimateUpAxis(centers, ups).up_in_world.dot(up), -0.9999);
  EXPECT_EQ(EstimateUpAxis({}, {}).source, "given");
}

TEST(Traits, SphereTraitsInMetricUnits) {
  ScalarGrid grid;
  const int n = 64;
  grid.Resize(n, n, n);
  grid.spacing = Eigen::Vector3f::Constant(1.0f / (n - 1));
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        grid.values[grid.Index(i, j, k)] = 0.3f - (grid.Position(i, j, k) - Eigen::Vector3f::Constant(0.5f)).norm();
  grid.PadWith(-1.0f);
  const TriangleMesh sphere = MarchingCubes(grid, {});
  UpAxis up;  // +z, given
  const PlantTraits t = ComputeTraits(sphere, up, 1000.0);  // metres → mm
  EXPECT_NEAR(t.height, 600.0, 6.0);
  EXPECT_NEAR(t.surface_area, 4 * M_PI * 300.0 * 300.0, 0.01 * 4 * M_PI * 300.0 * 300.0);
  EXPECT_NEAR(t.hull_volume, 4.0 / 3.0 * M_PI * 0.3 * 0.3 * 0.3 * 1e9, 0.02 * 4.0 / 3.0 * M_PI * 0.027 * 1e9);
  EXPECT_EQ(t.components, 1);
  const Json report = TraitsReport(t, ComputeTraits(sphere, up, 2000.0), up, "mm");
  EXPECT_EQ(report.at("units"), "mm");
  EXPECT_NEAR(report.at("range").at("height")[1].get<double>(), 1200.0, 12.0);
  EXPECT_NEAR(report.at("range").at("height")[0].get<double>(), 600.0, 6.0);
  EXPECT_EQ(report.at("up_axis_source"), "given");
  EXPECT_EQ(ComputeTraits(TriangleMesh{}, up).height, 0.0);
}

}  // namespace
}  // namespace plantnerf::mesh
