#include <gtest/gtest.h>

#include "core/geometry/ray.h"
#include "core/synth/mesh_bvh.h"
#include "core/synth/plant.h"
#include "core/synth/raycast_render.h"
#include "core/synth/regions.h"
#include "core/synth/trajectory.h"
#include "core/util/check.h"
#include "core/util/rng.h"
#include "tests/testing.h"

namespace plantnerf::synth {
namespace {

// A square [−1, 1]² at height z, labelled `label`.
void AddSquare(double z, int label, double half, TriangleMesh* mesh) {
  const int b = static_cast<int>(mesh->vertices.size());
  mesh->vertices.emplace_back(-half, -half, z);
  mesh->vertices.emplace_back(half, -half, z);
  mesh->vertices.emplace_back(half, half, z);
  mesh->vertices.emplace_back(-half, half, z);
  mesh->faces.emplace_back(b, b + 1, b + 2);
  mesh->faces.emplace_back(b, b + 2, b + 3);
  mesh->face_labels.push_back(label);
  mesh->face_labels.push_back(label);
}

RayHit BruteForce(const TriangleMesh& mesh, const Ray& ray) {
  // One-triangle BVHs, nearest of all.
  RayHit best;
  for (size_t f = 0; f < mesh.NumFaces(); ++f) {
    TriangleMesh one;
    for (int k = 0; k < 3; ++k) one.vertices.push_back(mesh.vertices[mesh.faces[f][k]]);
    one.faces.emplace_back(0, 1, 2);
    const RayHit h = MeshBvh(one).Intersect(ray);
    if (h.hit && h.t < best.t) {
      best = h;
      best.face = static_cast<int>(f);
    }
  }
  return best;
}

TEST(MeshBvh, HitsTheNearestOfTwoSquaresFromBothSides) {
  TriangleMesh mesh;
  AddSquare(0.0, 1, 1.0, &mesh);
  AddSquare(1.0, 2, 1.0, &mesh);
  const MeshBvh bvh(mesh);
  Ray down;
  down.origin = Eigen::Vector3f(0.2f, 0.3f, 3.0f);
  down.direction = Eigen::Vector3f(0, 0, -1);
  RayHit h = bvh.Intersect(down);
  ASSERT_TRUE(h.hit);
  EXPECT_FLOAT_EQ(h.t, 2.0f);
  EXPECT_EQ(mesh.face_labels[h.face], 2);
  Ray up;
  up.origin = Eigen::Vector3f(0.2f, 0.3f, -1.0f);
  up.direction = Eigen::Vector3f(0, 0, 1);
  h = bvh.Intersect(up);
  ASSERT_TRUE(h.hit);
  EXPECT_FLOAT_EQ(h.t, 1.0f);
  EXPECT_EQ(mesh.face_labels[h.face], 1);
  EXPECT_TRUE(bvh.Occluded(up, 0.0f, 1.5f));
  EXPECT_FALSE(bvh.Occluded(up, 0.0f, 0.5f));
  Ray miss = up;
  miss.origin.x() = 1.5f;
  EXPECT_FALSE(bvh.Intersect(miss).hit);
}

TEST(MeshBvh, AgreesWithBruteForceOnAPlant) {
  PlantOptions o;
  o.species = Species::kRosette;
  o.leaf_length_segments = 8;
  const SynthPlant plant = GeneratePlant(o);
  const MeshBvh bvh(plant.mesh);
  Rng rng(testing::kTestSeed);
  const auto box = plant.mesh.BoundingBox();
  int hits = 0;
  for (int i = 0; i < 60; ++i) {
    Ray ray;
    ray.origin = Eigen::Vector3f(rng.Uniform(-0.3, 0.3), rng.Uniform(-0.3, 0.3), 0.3f);
    const Eigen::Vector3f aim(rng.Uniform(box.min().x(), box.max().x()),
                              rng.Uniform(box.min().y(), box.max().y()),
                              rng.Uniform(box.min().z(), box.max().z()));
    ray.direction = (aim - ray.origin).normalized();
    const RayHit a = bvh.Intersect(ray), b = BruteForce(plant.mesh, ray);
    ASSERT_EQ(a.hit, b.hit) << i;
    if (a.hit) {
      ++hits;
      EXPECT_NEAR(a.t, b.t, 1e-6f);
    }
  }
  EXPECT_GT(hits, 5);
}

TEST(RegionOptions, DefaultsAreValid) {
  std::string error;
  EXPECT_TRUE(RegionOptions().IsValid(&error)) << error;
  RegionOptions bad;
  bad.min_views = 0;
  EXPECT_FALSE(bad.IsValid(&error));
}

TEST(Regions, HiddenUnderARoofIsOccludedEdgesAreEdges) {
  // A small leaf square under a big stem-labelled roof; cameras look from above, and one camera
  // looks from below (so the leaf is seen by only one camera: occluded at min_views = 2).
  TriangleMesh mesh;
  AddSquare(0.0, static_cast<int>(OrganLabel::kLeaf), 0.2, &mesh);
  AddSquare(0.5, static_cast<int>(OrganLabel::kStem), 2.0, &mesh);
  mesh.vertex_scalars[kEdgeDistanceScalar] = std::vector<float>(8, 1.0f);
  const Camera camera = Camera::Pinhole(200, 200, 100, 100, 100, 100);
  std::vector<Rigid3> above, below;
  for (int i = 0; i < 4; ++i) {
    above.push_back(LookAtCamFromWorld(Eigen::Vector3d::Zero(), 3.0, i * 1.5, 1.2));
  }
  below.push_back(LookAtCamFromWorld(Eigen::Vector3d::Zero(), 3.0, 0.3, -1.2));
  std::vector<Rigid3> all = above;
  all.push_back(below[0]);
  RegionLabels r = ComputeRegionLabels(mesh, camera, all);
  for (int v = 0; v < 4; ++v) {
    EXPECT_EQ(r.views_seen[v], 1);
    EXPECT_EQ(r.labels[v], RegionLabel::kOccluded);
  }
  for (int v = 4; v < 8; ++v) EXPECT_EQ(r.labels[v], RegionLabel::kStem);
  // Seen from two cameras below: the leaf is visible; edge distances decide surface vs edge.
  all.push_back(LookAtCamFromWorld(Eigen::Vector3d::Zero(), 3.0, 2.3, -1.1));
  mesh.vertex_scalars[kEdgeDistanceScalar] = {0.0f, 0.0f, 0.01f, 0.01f, 1, 1, 1, 1};
  r = ComputeRegionLabels(mesh, camera, all);
  EXPECT_EQ(r.labels[0], RegionLabel::kLeafEdge);
  EXPECT_EQ(r.labels[2], RegionLabel::kLeafSurface);
  EXPECT_EQ(r.counts[static_cast<int>(RegionLabel::kStem)], 4);
}

TEST(Regions, PlantOrbitHasEveryRegion) {
  PlantOptions o;
  o.species = Species::kCompoundLeaf;
  const SynthPlant plant = GeneratePlant(o);
  TrajectoryOptions t;
  t.num_frames = 12;
  t.width = 160;
  t.height = 120;
  const auto box = plant.mesh.BoundingBox();
  const HandheldTrajectory traj(t, box.center().cast<double>(), 0.5 * box.diagonal().norm());
  const RegionLabels r = ComputeRegionLabels(plant.mesh, traj.camera(), traj.AllCamFromWorld());
  for (int l = 1; l <= 5; ++l) EXPECT_GT(r.counts[l], 0) << RegionName(static_cast<RegionLabel>(l));
  EXPECT_EQ(r.counts[0], 0);
}

TEST(RaycastRender, LabelsDepthAndBackground) {
  std::string error;
  EXPECT_TRUE(RaycastOptions().IsValid(&error)) << error;
  SynthPlant plant;
  AddSquare(0.0, static_cast<int>(OrganLabel::kLeaf), 0.5, &plant.mesh);
  plant.mesh.vertex_colors.assign(4, Eigen::Vector3f(0.0f, 1.0f, 0.0f));
  const MeshBvh bvh(plant.mesh);
  // Looking straight down from z = 2: the square covers the centre, depth 2.
  const Camera camera = Camera::Pinhole(40, 30, 30, 30, 20.2, 15.2);  // edges between pixel centres
  const Rigid3 cam_from_world = LookAt(Eigen::Vector3d(0, 0, 2), Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitY());
  RaycastOptions o;
  o.background = Eigen::Vector3f(0.2f, 0.3f, 0.4f);
  o.ambient = 1.0f;
  o.diffuse = 0.0f;
  o.backlight = 0.0f;
  const RaycastImage img = RaycastRender(plant, bvh, camera, cam_from_world, o);
  const size_t centre = 15 * 40 + 20;
  EXPECT_EQ(img.labels[centre], static_cast<int>(OrganLabel::kLeaf));
  EXPECT_NEAR(img.depth[centre], 2.0f, 1e-5f);
  EXPECT_NEAR(img.rgb[3 * centre + 1], 1.0f, 1e-5f);
  EXPECT_EQ(img.labels[0], 0);
  EXPECT_FLOAT_EQ(img.rgb[2], 0.4f);
  // The square spans 0.5 / 2 · 30 = 7.5 px each side of the principal point: 15 × 15 pixels.
  int covered = 0;
  for (uint8_t l : img.labels) covered += l != 0;
  EXPECT_EQ(covered, 15 * 15);
  o.samples_per_axis = 0;
  EXPECT_THROW(RaycastRender(plant, bvh, camera, cam_from_world, o), UserError);
}

}  // namespace
}  // namespace plantnerf::synth
