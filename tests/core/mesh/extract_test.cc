// Uncertainty-filtered extraction (issue 7, acceptance 1): the filter removes a planted
// high-uncertainty floater and keeps the plant; exports round-trip with every attribute.
#include "core/mesh/extract.h"

#include <gtest/gtest.h>

#include "core/io/gltf_io.h"
#include "core/io/mesh_io.h"
#include "core/mesh/mesh_export.h"
#include "core/mesh/mesh_topology.h"
#include "core/util/check.h"
#include "core/util/file.h"
#include "tests/core/mesh/analytic_field.h"
#include "tests/testing.h"

namespace plantnerf::mesh {
namespace {

SceneBox Box() {
  SceneBox box;
  box.min_in_world = Eigen::Vector3f(-1, -1, -1);
  box.scale = 2.0f;
  return box;
}

OccupancyGrid GridFor(const testing::AnalyticField& field) {
  OccupancyGridOptions o;
  o.resolution = 32;
  OccupancyGrid grid(o);
  std::vector<float> ema(32 * 32 * 32);
  for (int k = 0; k < 32; ++k)
    for (int j = 0; j < 32; ++j)
      for (int i = 0; i < 32; ++i) {
        // max over the cell's corners and centre, so thin shells are not missed
        float s = 0.0f;
        for (float dz : {0.0f, 0.5f, 1.0f})
          for (float dy : {0.0f, 0.5f, 1.0f})
            for (float dx : {0.0f, 0.5f, 1.0f}) {
              const float x[3] = {(i + dx) / 32, (j + dy) / 32, (k + dz) / 32};
              s = std::max(s, field.Density(x));
            }
        ema[i + 32 * (j + 32 * k)] = s;
      }
  grid.SetDensityEma(ema);
  return grid;
}

MeshOptions Options() {
  MeshOptions options;
  options.resolution = 64;
  options.iso = 25.0f;
  options.mc_passes = 6;
  options.view_directions = {Eigen::Vector3f::UnitX(), -Eigen::Vector3f::UnitZ()};
  options.filter_rule = FilterRule::kPaper;
  // Threshold 1.5 · 0.025 = 0.0375: plant U_total = 0.01, floater ≈ 0.01 + 1/12 (U_ep per channel:
  // the pass colour is uniform in [0, 1] in each channel).
  options.q_hat = 0.025;
  return options;
}

TEST(ExtractMesh, DefaultOptionsAreValid) {
  std::string error;
  EXPECT_TRUE(MeshOptions{}.IsValid(&error)) << error;
  MeshOptions bad;
  bad.mc_passes = 1;
  EXPECT_FALSE(bad.IsValid(&error));
  bad = {};
  bad.resolution = 4;
  EXPECT_FALSE(bad.IsValid(&error));
  bad = {};
  bad.iso = -1.0f;
  EXPECT_FALSE(bad.IsValid(&error));
  testing::AnalyticField field;
  EXPECT_THROW(ExtractMesh(field, nullptr, Box(), bad), UserError);
}

TEST(ExtractMesh, PointUncertaintySeparatesPlantAndFloater) {
  testing::AnalyticField field;
  const float pts[6] = {0.4f, 0.5f, 0.5f, 0.78f, 0.5f, 0.5f};
  std::vector<float> rgb, u_al, u_ep;
  PointUncertainty(field, pts, 2, Options(), &rgb, &u_al, &u_ep);
  EXPECT_NEAR(u_al[0], 0.01f, 1e-6f);
  EXPECT_NEAR(u_ep[0], 0.0f, 1e-9f);
  EXPECT_GT(u_ep[1], 0.02f);
  EXPECT_NEAR(rgb[1], 0.7f, 1e-5f);
}

TEST(ExtractMesh, FilterRemovesFloaterKeepsPlant) {
  testing::AnalyticField field;
  const OccupancyGrid grid = GridFor(field);
  const MeshResult result = ExtractMesh(field, &grid, Box(), Options());
  const MeshSummary& s = result.summary;
  EXPECT_GT(s.points_inside, 0);
  EXPECT_GT(s.points_filtered, 0);
  EXPECT_LT(s.points_sampled, int64_t{s.grid_nx} * s.grid_ny * s.grid_nz);  // sparse
  EXPECT_NEAR(s.threshold, 0.0375, 1e-12);
  int n_unfiltered = 0, n_filtered = 0;
  FaceComponents(result.unfiltered, &n_unfiltered);
  FaceComponents(result.filtered, &n_filtered);
  EXPECT_EQ(n_unfiltered, 2);
  EXPECT_EQ(n_filtered, 1);
  // World coordinates: plant ball centre (0.4,0.5,0.5)·2 − 1 = (−0.2, 0, 0), radius 0.3.
  const Eigen::AlignedBox3f box = result.filtered.BoundingBox();
  EXPECT_NEAR(box.max().x(), 0.1f, 0.03f);
  EXPECT_NEAR(box.min().x(), -0.5f, 0.03f);
  EXPECT_GT(result.unfiltered.BoundingBox().max().x(), 0.7f);
  // σ = 25 (the iso) lies 0.0075 outside the unit-box radius 0.15: world radius 0.315.
  const double plant_volume = 4.0 / 3.0 * M_PI * 0.315 * 0.315 * 0.315;
  EXPECT_NEAR(result.filtered.Volume() / plant_volume, 1.0, 0.03);
  const EdgeReport report = AnalyzeEdges(result.filtered);
  EXPECT_TRUE(report.Watertight());
  EXPECT_TRUE(report.ConsistentlyWound());
  // Attributes: plant colour and low uncertainty on the filtered mesh.
  std::string error;
  ASSERT_TRUE(result.filtered.IsConsistent(&error)) << error;
  ASSERT_EQ(result.filtered.vertex_colors.size(), result.filtered.NumVertices());
  const auto& u_ep = result.filtered.vertex_scalars.at(kUncertaintyEp);
  const auto& u_al = result.filtered.vertex_scalars.at(kUncertaintyAl);
  for (size_t v = 0; v < u_ep.size(); v += 17) {
    EXPECT_LT(u_ep[v], 1e-6f);
    EXPECT_NEAR(u_al[v], 0.01f, 1e-6f);
    EXPECT_NEAR(result.filtered.vertex_colors[v].y(), 0.7f, 1e-4f);
  }
  const auto& u_ep_all = result.unfiltered.vertex_scalars.at(kUncertaintyEp);
  EXPECT_GT(*std::max_element(u_ep_all.begin(), u_ep_all.end()), 0.02f);
}

TEST(ExtractMesh, HalfWidthRuleThresholdIsAColourTolerance) {
  MeshOptions options;
  options.filter_rule = FilterRule::kHalfWidth;
  options.q_hat = 2.0;
  options.filter_factor = 1.5;
  options.color_tolerance = 0.45;
  options.epsilon = 1e-6;
  // factor·q̂·sqrt(U + ε) = τ  ⇔  U = (τ / (factor·q̂))² − ε = 0.15² − 1e-6.
  EXPECT_NEAR(FilterThreshold(options), 0.0225 - 1e-6, 1e-12);
  options.color_tolerance = 0.9;  // twice the tolerance: four times the variance
  EXPECT_NEAR(FilterThreshold(options), 0.09 - 1e-6, 1e-12);
  options.q_hat = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(std::isinf(FilterThreshold(options)));
  options.q_hat = 2.0;
  options.threshold_override = 0.3;
  EXPECT_EQ(FilterThreshold(options), 0.3);
  options.threshold_override = 0.0;
  options.filter_rule = FilterRule::kPaper;
  EXPECT_NEAR(FilterThreshold(options), 3.0, 1e-12);
  FilterRule rule = FilterRule::kPaper;
  EXPECT_TRUE(ParseFilterRule("halfwidth", &rule));
  EXPECT_EQ(rule, FilterRule::kHalfWidth);
  EXPECT_FALSE(ParseFilterRule("quantile", &rule));
  std::string error;
  options.color_tolerance = 0.0;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("color_tolerance"), std::string::npos) << error;
}

TEST(ExtractMesh, HalfWidthRuleRemovesFloaterKeepsPlant) {
  testing::AnalyticField field;
  const OccupancyGrid grid = GridFor(field);
  MeshOptions options = Options();
  options.filter_rule = FilterRule::kHalfWidth;
  options.q_hat = 2.0;            // a typical q̂(0.1) of real calibrations
  options.color_tolerance = 0.45; // threshold 0.0225: plant U_total 0.01 stays, floater ≈ 0.26 goes
  const MeshResult result = ExtractMesh(field, &grid, Box(), options);
  EXPECT_NEAR(result.summary.threshold, 0.0225 - 1e-6, 1e-9);
  EXPECT_EQ(result.summary.filter_rule, "halfwidth");
  EXPECT_GT(result.summary.points_filtered, 0);
  EXPECT_GT(result.summary.u_total_p99, result.summary.u_total_p50);
  int n_unfiltered = 0, n_filtered = 0;
  FaceComponents(result.unfiltered, &n_unfiltered);
  FaceComponents(result.filtered, &n_filtered);
  EXPECT_EQ(n_unfiltered, 2);
  EXPECT_EQ(n_filtered, 1);
  const double plant_volume = 4.0 / 3.0 * M_PI * 0.315 * 0.315 * 0.315;
  EXPECT_NEAR(result.filtered.Volume() / plant_volume, 1.0, 0.03);
  // Looser τ: (1.8 / 3)² = 0.36 > the floater's ≈ 0.26, so nothing is removed.
  options.color_tolerance = 1.8;
  EXPECT_EQ(ExtractMesh(field, &grid, Box(), options).summary.points_filtered, 0);
}

TEST(ExtractMesh, InfiniteQHatKeepsEverything) {
  testing::AnalyticField field;
  const OccupancyGrid grid = GridFor(field);
  MeshOptions options = Options();
  options.q_hat = std::numeric_limits<double>::infinity();
  const MeshResult result = ExtractMesh(field, &grid, Box(), options);
  EXPECT_EQ(result.summary.points_filtered, 0);
  EXPECT_EQ(result.filtered.NumFaces(), result.unfiltered.NumFaces());
}

TEST(ExtractMesh, ExportsRoundTripWithAllAttributes) {
  testing::AnalyticField field;
  const OccupancyGrid grid = GridFor(field);
  const MeshResult result = ExtractMesh(field, &grid, Box(), Options());
  testing::TempDir dir;
  MeshExportOptions exp;
  exp.units = "m";
  exp.up_axis = "+z";
  WriteMeshFiles(dir.path(), "plant", result.filtered, exp);
  const TriangleMesh& mesh = result.filtered;
  const TriangleMesh ply = ReadPly(dir / "plant.ply");
  Json extras;
  const TriangleMesh glb = ReadGltf(dir / "plant.glb", &extras);
  EXPECT_EQ(extras.at("units"), "m");
  for (const TriangleMesh* back : {&ply, &glb}) {
    ASSERT_EQ(back->NumVertices(), mesh.NumVertices());
    ASSERT_EQ(back->NumFaces(), mesh.NumFaces());
    ASSERT_EQ(back->vertex_colors.size(), mesh.NumVertices());
    ASSERT_EQ(back->vertex_normals.size(), mesh.NumVertices());
    ASSERT_TRUE(back->vertex_scalars.count(kUncertaintyAl));
    ASSERT_TRUE(back->vertex_scalars.count(kUncertaintyEp));
    for (size_t v = 0; v < mesh.NumVertices(); v += 7) {
      EXPECT_EQ(back->vertices[v], mesh.vertices[v]);
      EXPECT_NEAR((back->vertex_colors[v] - mesh.vertex_colors[v]).norm(), 0.0f, 1.0f / 255);
      EXPECT_EQ(back->vertex_scalars.at(kUncertaintyAl)[v], mesh.vertex_scalars.at(kUncertaintyAl)[v]);
      EXPECT_EQ(back->vertex_scalars.at(kUncertaintyEp)[v], mesh.vertex_scalars.at(kUncertaintyEp)[v]);
    }
    EXPECT_EQ(back->faces, mesh.faces);
  }
  // PLY header names the scalars and the units, as CloudCompare / MeshLab will show them.
  const std::string header = ReadFileToString(dir / "plant.ply").substr(0, 800);
  EXPECT_NE(header.find("property float uncertainty_al"), std::string::npos) << header;
  EXPECT_NE(header.find("property float uncertainty_ep"), std::string::npos);
  EXPECT_NE(header.find("comment units m"), std::string::npos);
}

}  // namespace
}  // namespace plantnerf::mesh
