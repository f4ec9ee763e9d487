#include "core/synth/plant.h"

#include <gtest/gtest.h>

#include <numeric>

#include "core/synth/plant_parts.h"
#include "core/util/check.h"
#include "tests/testing.h"

namespace plantnerf::synth {
namespace {

TEST(PlantOptions, DefaultsAreValid) {
  std::string error;
  EXPECT_TRUE(PlantOptions().IsValid(&error)) << error;
}

TEST(PlantOptions, RejectsBadValues) {
  PlantOptions o;
  o.size_scale = 0;
  std::string error;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("size_scale"), std::string::npos);
  EXPECT_THROW(GeneratePlant(o), UserError);
  o = PlantOptions();
  o.leaf_width_segments = 3;
  EXPECT_FALSE(o.IsValid(&error));
}

TEST(Species, NamesRoundTrip) {
  for (Species s : AllSpecies()) EXPECT_EQ(SpeciesFromName(SpeciesName(s)), s);
  EXPECT_EQ(SpeciesFromName("maize"), Species::kStrapLeaf);
  EXPECT_FALSE(SpeciesFromName("cactus").has_value());
}

class EverySpecies : public ::testing::TestWithParam<Species> {};

TEST_P(EverySpecies, MeshIsLabelledAndTraitsAreConsistent) {
  PlantOptions o;
  o.species = GetParam();
  o.seed = testing::kTestSeed;
  const SynthPlant plant = GeneratePlant(o);
  std::string why;
  ASSERT_TRUE(plant.mesh.IsConsistent(&why)) << why;
  ASSERT_EQ(plant.mesh.face_labels.size(), plant.mesh.NumFaces());
  ASSERT_EQ(plant.mesh.vertex_uvs.size(), plant.mesh.NumVertices());
  ASSERT_TRUE(plant.mesh.vertex_scalars.count(kEdgeDistanceScalar));
  int count[4] = {0, 0, 0, 0};
  for (int l : plant.mesh.face_labels) {
    ASSERT_GE(l, 1);
    ASSERT_LE(l, 3);
    ++count[l];
  }
  EXPECT_GT(count[1], 100) << "leaves";
  EXPECT_GT(count[2], 50) << "stems";
  EXPECT_GT(count[3], 10) << "fruits/flowers";
  // A renderable size: tens of thousands of triangles, not millions.
  EXPECT_LT(plant.mesh.NumFaces(), 120000u);

  const PlantTraits& t = plant.traits;
  EXPECT_EQ(t.species, SpeciesName(GetParam()));
  EXPECT_GT(t.height_m, 0.05);
  EXPECT_LT(t.height_m, 1.5);
  EXPECT_NEAR(t.leaf_area_m2, plant.mesh.AreaWithLabel(1), 1e-9);
  EXPECT_GT(t.leaf_area_m2, 1e-4);
  ASSERT_GE(t.internode_lengths_m.size(), 3u);
  for (double l : t.internode_lengths_m) EXPECT_GT(l, 0.0);
  // Internodes run along the main stem: together no longer than it.
  const double sum = std::accumulate(t.internode_lengths_m.begin(), t.internode_lengths_m.end(), 0.0);
  EXPECT_LE(sum, t.stem_length_m * 1.0001);
  EXPECT_GT(sum, 0.8 * t.stem_length_m);
  ASSERT_GE(t.divergence_angles_deg.size(), 2u);
  for (double a : t.divergence_angles_deg) {
    EXPECT_GE(a, 0.0);
    EXPECT_LT(a, 360.0);
  }
  // The plant stands on the ground at the origin.
  EXPECT_NEAR(t.bbox_min.z(), 0.0, 0.02);
  EXPECT_LT(std::abs(0.5 * (t.bbox_min.x() + t.bbox_max.x())), t.height_m);
  const Json j = t.ToJson();
  EXPECT_EQ(j.at("internode_lengths_m").size(), t.internode_lengths_m.size());
}

INSTANTIATE_TEST_SUITE_P(Synth, EverySpecies,
                         ::testing::Values(Species::kRosette, Species::kStrapLeaf, Species::kCompoundLeaf));

TEST(Plant, PhyllotaxisFollowsThePreset) {
  PlantOptions o;
  o.species = Species::kStrapLeaf;
  for (double a : GeneratePlant(o).traits.divergence_angles_deg) EXPECT_NEAR(a, 180.0, 12.5);
  o.species = Species::kRosette;
  const PlantTraits t = GeneratePlant(o).traits;
  for (double a : t.divergence_angles_deg) EXPECT_NEAR(a, 137.5, 10.5);
  ASSERT_GE(t.rosette_divergence_angles_deg.size(), 8u);
  for (double a : t.rosette_divergence_angles_deg) EXPECT_NEAR(a, 137.5, 8.5);
}

TEST(Plant, SameSeedIsIdenticalDifferentSeedDiffers) {
  PlantOptions o;
  o.species = Species::kCompoundLeaf;
  o.seed = 7;
  const SynthPlant a = GeneratePlant(o), b = GeneratePlant(o);
  ASSERT_EQ(a.mesh.NumVertices(), b.mesh.NumVertices());
  EXPECT_EQ(0, std::memcmp(a.mesh.vertices.data(), b.mesh.vertices.data(),
                           a.mesh.NumVertices() * sizeof(Eigen::Vector3f)));
  EXPECT_EQ(a.mesh.face_labels, b.mesh.face_labels);
  EXPECT_EQ(a.texture.rgb, b.texture.rgb);
  o.seed = 8;
  const SynthPlant c = GeneratePlant(o);
  EXPECT_NE(a.traits.height_m, c.traits.height_m);
  EXPECT_NE(a.traits.leaf_area_m2, c.traits.leaf_area_m2);
}

TEST(Plant, FruitsAndFlowersAreOptional) {
  PlantOptions o;
  o.species = Species::kCompoundLeaf;
  o.fruits = false;
  o.flowers = false;
  const SynthPlant plant = GeneratePlant(o);
  for (int l : plant.mesh.face_labels) EXPECT_NE(l, static_cast<int>(OrganLabel::kFruit));
  EXPECT_EQ(plant.traits.num_fruits, 0);
}

TEST(PlantParts, LeafAreaAndEdgeDistances) {
  TriangleMesh mesh;
  std::vector<float> edge;
  LeafShape flat;
  flat.length = 0.1;
  flat.max_width = 0.04;
  flat.teeth = 0;
  flat.droop = 0;
  flat.cup = 0;
  flat.elevation = 0;
  const double area = AppendLeaf(flat, Eigen::Vector3d::Zero(), Eigen::Vector3f::Ones(), 200, 8, &mesh, &edge);
  // A flat blade with a sin^0.8 profile: the area lies between a rhombus and the bounding box.
  EXPECT_GT(area, 0.5 * 0.1 * 0.04);
  EXPECT_LT(area, 0.1 * 0.04);
  EXPECT_NEAR(area, mesh.Area(), 1e-12);
  ASSERT_EQ(edge.size(), mesh.NumVertices());
  // Margin vertices (first and last column) are at distance 0 from the edge; the midrib is not.
  EXPECT_FLOAT_EQ(edge[0], 0.0f);
  const int row = 100 * 9;  // middle row, nw + 1 = 9 columns
  EXPECT_FLOAT_EQ(edge[row + 8], 0.0f);
  EXPECT_GT(edge[row + 4], 0.01f);
  for (const auto& v : mesh.vertices) EXPECT_NEAR(v.z(), 0.0f, 1e-6f);  // flat
}

TEST(PlantParts, TubeIsClosed) {
  TriangleMesh mesh;
  std::vector<float> edge;
  const double r = 0.01, h = 0.2;
  AppendTube({Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 0, h)}, {r, r}, Eigen::Vector3f::Ones(), 2, 64, &mesh, &edge);
  // A closed cylinder: volume close to pi r^2 h (64-gon), positive with outward winding.
  EXPECT_NEAR(mesh.Volume(), 3.14159265 * r * r * h, 0.01 * 3.14159265 * r * r * h);
}

TEST(PlantParts, SphereVolume) {
  TriangleMesh mesh;
  std::vector<float> edge;
  AppendSphere(Eigen::Vector3d(1, 2, 3), 0.5, Eigen::Vector3f::Ones(), 3, 64, 128, &mesh, &edge);
  EXPECT_NEAR(mesh.Volume(), 4.0 / 3.0 * 3.14159265 * 0.125, 0.01 * 0.5236);
  EXPECT_NEAR(mesh.Area(), 4 * 3.14159265 * 0.25, 0.01 * 3.1416);
}

}  // namespace
}  // namespace plantnerf::synth
