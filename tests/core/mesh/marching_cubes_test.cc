// Marching cubes on analytic shapes (issue 7, acceptance 1): area and volume within 1 %,
// watertight, consistently wound with outward normals; attributes interpolated; sparse variant.
#include "core/mesh/marching_cubes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "core/mesh/mesh_topology.h"
#include "core/util/check.h"
#include "core/util/rng.h"
#include "tests/testing.h"

namespace plantnerf::mesh {
namespace {

// Samples f on an n³ grid over [0,1]³ (the outer layer padded to −1 so the surface closes).
ScalarGrid SampleGrid(int n, const std::function<float(const Eigen::Vector3f&)>& f) {
  ScalarGrid grid;
  grid.Resize(n, n, n);
  grid.spacing = Eigen::Vector3f::Constant(1.0f / (n - 1));
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) grid.values[grid.Index(i, j, k)] = f(grid.Position(i, j, k));
  grid.PadWith(-1.0f);
  return grid;
}

void ExpectClosedAndOutward(const TriangleMesh& mesh) {
  const EdgeReport report = AnalyzeEdges(mesh);
  EXPECT_GT(report.num_edges, 0);
  EXPECT_EQ(report.boundary_edges, 0);
  EXPECT_EQ(report.non_manifold_edges, 0);
  EXPECT_EQ(report.inconsistent_edges, 0);
  EXPECT_EQ(report.degenerate_faces, 0);
  EXPECT_TRUE(report.Watertight());
  EXPECT_TRUE(report.ConsistentlyWound());
  EXPECT_GT(mesh.Volume(), 0.0);
  // Euler characteristic V − E + F of a closed surface is even.
  const int64_t euler = static_cast<int64_t>(mesh.NumVertices()) - report.num_edges +
                        static_cast<int64_t>(mesh.NumFaces());
  EXPECT_EQ(euler % 2, 0);
}

TEST(MarchingCubes, DefaultOptionsAreValid) {
  std::string error;
  EXPECT_TRUE(MarchingCubesOptions{}.IsValid(&error)) << error;
  MarchingCubesOptions bad;
  bad.block_size = 0;
  EXPECT_FALSE(bad.IsValid(&error));
  bad = {};
  bad.iso = std::nanf("");
  EXPECT_FALSE(bad.IsValid(&error));
}

TEST(MarchingCubes, SphereAreaVolumeWatertight) {
  const float r = 0.35f;
  const Eigen::Vector3f c(0.5f, 0.48f, 0.51f);
  const ScalarGrid grid = SampleGrid(96, [&](const Eigen::Vector3f& x) { return r - (x - c).norm(); });
  MarchingCubesSummary summary;
  const TriangleMesh mesh = MarchingCubes(grid, {}, &summary);
  EXPECT_EQ(summary.num_faces, static_cast<int64_t>(mesh.NumFaces()));
  EXPECT_GT(summary.cubes_crossed, 1000);
  const double area = 4.0 * M_PI * r * r, volume = 4.0 / 3.0 * M_PI * r * r * r;
  EXPECT_NEAR(mesh.Area() / area, 1.0, 0.01);
  EXPECT_NEAR(mesh.Volume() / volume, 1.0, 0.01);
  ExpectClosedAndOutward(mesh);
  int components = 0;
  FaceComponents(mesh, &components);
  EXPECT_EQ(components, 1);
  // Euler characteristic 2 (a sphere) and outward normals.
  const EdgeReport report = AnalyzeEdges(mesh);
  EXPECT_EQ(static_cast<int64_t>(mesh.NumVertices()) - report.num_edges +
                static_cast<int64_t>(mesh.NumFaces()), 2);
  ASSERT_EQ(mesh.vertex_normals.size(), mesh.NumVertices());
  for (size_t v = 0; v < mesh.NumVertices(); v += 97) {
    EXPECT_GT(mesh.vertex_normals[v].dot((mesh.vertices[v] - c).normalized()), 0.99f);
    EXPECT_NEAR((mesh.vertices[v] - c).norm(), r, 2e-3f);
  }
}

TEST(MarchingCubes, TorusAreaVolumeWatertight) {
  const float big = 0.28f, small = 0.11f;
  const Eigen::Vector3f c(0.5f, 0.5f, 0.5f);
  const ScalarGrid grid = SampleGrid(112, [&](const Eigen::Vector3f& x) {
    const Eigen::Vector3f d = x - c;
    const float q = std::hypot(d.x(), d.y()) - big;
    return small - std::hypot(q, d.z());
  });
  const TriangleMesh mesh = MarchingCubes(grid, {});
  const double area = 4.0 * M_PI * M_PI * big * small;
  const double volume = 2.0 * M_PI * M_PI * big * small * small;
  EXPECT_NEAR(mesh.Area() / area, 1.0, 0.01);
  EXPECT_NEAR(mesh.Volume() / volume, 1.0, 0.01);
  ExpectClosedAndOutward(mesh);
  const EdgeReport report = AnalyzeEdges(mesh);
  EXPECT_EQ(static_cast<int64_t>(mesh.NumVertices()) - report.num_edges +
                static_cast<int64_t>(mesh.NumFaces()), 0);  // genus 1
}

TEST(MarchingCubes, RandomFieldsStayClosedAndConsistent) {
  // Noise exercises every case, including ambiguous faces and cubes.
  Rng rng(testing::kTestSeed);
  for (int trial = 0; trial < 5; ++trial) {
    ScalarGrid grid;
    grid.Resize(14, 12, 13);
    for (auto& v : grid.values) v = static_cast<float>(rng.Uniform(-1.0, 1.0));
    grid.PadWith(-1.0f);
    const TriangleMesh mesh = MarchingCubes(grid, {});
    ExpectClosedAndOutward(mesh);
  }
}

TEST(MarchingCubes, AttributesInterpolateLinearly) {
  ScalarGrid grid = SampleGrid(40, [](const Eigen::Vector3f& x) { return 0.3f - (x - Eigen::Vector3f(0.5f, 0.5f, 0.5f)).norm(); });
  const int ch = grid.AddAttribute("u", 0.0f);
  for (int k = 0; k < grid.nz; ++k)
    for (int j = 0; j < grid.ny; ++j)
      for (int i = 0; i < grid.nx; ++i)
        grid.attributes[ch][grid.Index(i, j, k)] = 2.0f * grid.Position(i, j, k).x() + 1.0f;
  const TriangleMesh mesh = MarchingCubes(grid, {});
  ASSERT_TRUE(mesh.vertex_scalars.count("u"));
  std::string error;
  ASSERT_TRUE(mesh.IsConsistent(&error)) << error;
  for (size_t v = 0; v < mesh.NumVertices(); ++v) {
    EXPECT_NEAR(mesh.vertex_scalars.at("u")[v], 2.0f * mesh.vertices[v].x() + 1.0f, 1e-4f);
  }
}

TEST(MarchingCubes, BlockMaskVisitsOnlyMarkedBlocksAndMatchesDense) {
  const ScalarGrid grid = SampleGrid(65, [](const Eigen::Vector3f& x) { return 0.12f - (x - Eigen::Vector3f(0.3f, 0.3f, 0.3f)).norm(); });
  MarchingCubesSummary dense_summary, sparse_summary;
  const TriangleMesh dense = MarchingCubes(grid, {}, &dense_summary);
  MarchingCubesOptions options;
  const int nb = NumBlocks(grid.nx, options.block_size);
  ASSERT_EQ(nb, 8);
  options.block_mask.assign(nb * nb * nb, 0);
  // Mark the blocks the sphere's bounding box overlaps (cubes 11…27 → blocks 1…3).
  for (int k = 1; k <= 3; ++k)
    for (int j = 1; j <= 3; ++j)
      for (int i = 1; i <= 3; ++i) options.block_mask[i + nb * (j + nb * k)] = 1;
  const TriangleMesh sparse = MarchingCubes(grid, options, &sparse_summary);
  EXPECT_LT(sparse_summary.cubes_visited, dense_summary.cubes_visited / 5);
  EXPECT_EQ(sparse.NumFaces(), dense.NumFaces());
  EXPECT_NEAR(sparse.Area(), dense.Area(), 1e-9);
  EXPECT_NEAR(sparse.Volume(), dense.Volume(), 1e-9);
  ExpectClosedAndOutward(sparse);
}

TEST(MarchingCubes, RemoveSmallComponentsDropsFloater) {
  const ScalarGrid grid = SampleGrid(64, [](const Eigen::Vector3f& x) {
    const float big = 0.25f - (x - Eigen::Vector3f(0.4f, 0.5f, 0.5f)).norm();
    const float tiny = 0.04f - (x - Eigen::Vector3f(0.85f, 0.5f, 0.5f)).norm();
    return std::max(big, tiny);
  });
  TriangleMesh mesh = MarchingCubes(grid, {});
  int n = 0;
  FaceComponents(mesh, &n);
  EXPECT_EQ(n, 2);
  ComponentFilterOptions options;
  options.min_area_fraction = 0.05;  // the floater has ≈ 2.6 % of the big sphere's area
  ComponentFilterSummary summary;
  const TriangleMesh kept = RemoveSmallComponents(mesh, options, &summary);
  EXPECT_EQ(summary.components_before, 2);
  EXPECT_EQ(summary.components_kept, 1);
  EXPECT_GT(summary.faces_removed, 0);
  EXPECT_LT(kept.BoundingBox().max().x(), 0.7f);
  std::string error;
  EXPECT_TRUE(kept.IsConsistent(&error)) << error;
  ExpectClosedAndOutward(kept);
  EXPECT_TRUE(ComponentFilterOptions{}.IsValid(&error)) << error;
}

}  // namespace
}  // namespace plantnerf::mesh
