// Acceptance 2 at mesh level: Chamfer / F-score (core/eval/point_metrics.h) of marching-cubes
// meshes — a mesh against itself is 0, a mesh shifted by d gives ≈ d, F-score sanity cases.
#include <gtest/gtest.h>

#include "core/eval/point_metrics.h"
#include "core/mesh/marching_cubes.h"
#include "tests/testing.h"

namespace plantnerf::mesh {
namespace {

TriangleMesh Sphere(float r) {
  ScalarGrid grid;
  const int n = 48;
  grid.Resize(n, n, n);
  grid.spacing = Eigen::Vector3f::Constant(1.0f / (n - 1));
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        grid.values[grid.Index(i, j, k)] = r - (grid.Position(i, j, k) - Eigen::Vector3f::Constant(0.5f)).norm();
  grid.PadWith(-1.0f);
  return MarchingCubes(grid, {});
}

std::vector<Eigen::Vector3f> Sample(const TriangleMesh& m, uint64_t seed) {
  return eval::SampleSurface(m.vertices, m.faces, 20000, seed);
}

TEST(MeshMetrics, ChamferOfAMeshWithItselfIsZero) {
  const TriangleMesh m = Sphere(0.3f);
  const auto p = Sample(m, testing::kTestSeed);
  const eval::PointMetrics same = eval::ComparePointSets(p, p);
  EXPECT_EQ(same.chamfer, 0.0);
  EXPECT_EQ(same.f_score, 1.0);
}

TEST(MeshMetrics, ShiftedMeshGivesTheShift) {
  const TriangleMesh m = Sphere(0.3f);
  TriangleMesh shifted = m;
  const float d = 0.02f;
  for (auto& v : shifted.vertices) v.x() += d;
  const auto p = Sample(m, testing::kTestSeed), q = Sample(shifted, testing::kTestSeed + 1);
  eval::PointMetricOptions options;
  options.threshold = 0.005;  // well below the shift
  const eval::PointMetrics r = eval::ComparePointSets(q, p, options);
  // A sphere shifted along x: the nearest-point distance is |d·cos θ| on average ≈ d/2 … d;
  // bounded by d and clearly non-zero.
  EXPECT_GT(r.chamfer, 0.3 * d);
  EXPECT_LT(r.chamfer, 1.05 * d);
  EXPECT_LT(r.f_score, 0.6);
  options.threshold = 0.05;  // well above the shift: everything matches
  EXPECT_EQ(eval::ComparePointSets(q, p, options).f_score, 1.0);
}

TEST(MeshMetrics, MissingHalfHalvesRecallNotPrecision) {
  const TriangleMesh m = Sphere(0.3f);
  const auto gt = Sample(m, testing::kTestSeed);
  std::vector<Eigen::Vector3f> half;
  for (const auto& x : gt) if (x.z() > 0.5f) half.push_back(x);
  eval::PointMetricOptions options;
  options.threshold = 0.01;
  const eval::PointMetrics r = eval::ComparePointSets(half, gt, options);
  EXPECT_EQ(r.precision, 1.0);
  EXPECT_NEAR(r.recall, 0.5, 0.05);
  EXPECT_NEAR(r.f_score, 2 * 0.5 / 1.5, 0.05);
}

}  // namespace
}  // namespace plantnerf::mesh
