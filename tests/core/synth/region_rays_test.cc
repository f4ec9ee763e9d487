// Region labels of rays (core/synth/region_rays.h): the per-pixel regions the uncertainty stage
// stores in the residual file agree with the renderer's organ labels and the per-vertex regions.
#include "core/synth/region_rays.h"

#include <gtest/gtest.h>

#include "core/geometry/ray.h"
#include "core/io/mesh_io.h"
#include "core/synth/mesh_bvh.h"
#include "core/synth/plant.h"
#include "core/synth/raycast_render.h"
#include "core/synth/regions.h"
#include "core/synth/trajectory.h"
#include "core/util/check.h"
#include "tests/testing.h"

namespace plantnerf::synth {
namespace {

TEST(RegionRays, AgreeWithOrganLabelsOfTheRender) {
  PlantOptions o;
  o.species = Species::kCompoundLeaf;
  SynthPlant plant = GeneratePlant(o);
  TrajectoryOptions t;
  t.num_frames = 12;
  t.width = 80;
  t.height = 60;
  const auto box = plant.mesh.BoundingBox();
  const HandheldTrajectory traj(t, box.center().cast<double>(), 0.5 * box.diagonal().norm());
  const RegionLabels regions = ComputeRegionLabels(plant.mesh, traj.camera(), traj.AllCamFromWorld());
  std::vector<float> region(plant.mesh.NumVertices());
  for (size_t v = 0; v < region.size(); ++v) region[v] = static_cast<float>(regions.labels[v]);
  plant.mesh.vertex_scalars["region"] = region;
  // Through a PLY file, as the uncertainty stage reads gt_mesh.ply.
  testing::TempDir dir;
  WritePly(dir / "gt_mesh.ply", plant.mesh);
  const RegionRayLabeler labeler = RegionRayLabeler::FromPly(dir / "gt_mesh.ply");

  const MeshBvh bvh(plant.mesh);
  const Rigid3 pose = traj.AllCamFromWorld()[3];
  const RaycastImage img = RaycastRender(plant, bvh, traj.camera(), pose);
  const std::vector<Ray> rays = GenerateRays(traj.camera(), pose);
  std::vector<float> origins, directions;
  for (const Ray& r : rays) {
    for (int c = 0; c < 3; ++c) {
      origins.push_back(r.origin[c]);
      directions.push_back(r.direction[c]);
    }
  }
  const std::vector<uint8_t> labels = labeler.Label(origins.data(), directions.data(), rays.size());
  ASSERT_EQ(labels.size(), img.labels.size());
  std::vector<int> counts(6, 0);
  for (size_t i = 0; i < labels.size(); ++i) {
    const auto r = static_cast<RegionLabel>(labels[i]);
    ++counts[labels[i]];
    switch (static_cast<OrganLabel>(img.labels[i])) {
      case OrganLabel::kBackground: EXPECT_EQ(r, RegionLabel::kNone) << i; break;
      case OrganLabel::kLeaf:
        EXPECT_TRUE(r == RegionLabel::kLeafSurface || r == RegionLabel::kLeafEdge ||
                    r == RegionLabel::kOccluded) << i << " " << RegionName(r);
        break;
      case OrganLabel::kStem:
        EXPECT_TRUE(r == RegionLabel::kStem || r == RegionLabel::kOccluded) << i << " " << RegionName(r);
        break;
      case OrganLabel::kFruit:
        EXPECT_TRUE(r == RegionLabel::kFruit || r == RegionLabel::kOccluded) << i << " " << RegionName(r);
        break;
    }
  }
  EXPECT_GT(counts[0], 0);
  EXPECT_GT(counts[1], 0);  // the plant is in view, leaves first of all
  EXPECT_GT(counts[2], 0);
}

TEST(RegionRays, RefusesAMeshWithoutRegions) {
  testing::TempDir dir;
  TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.faces = {{0, 1, 2}};
  WritePly(dir / "plain.ply", mesh);
  try {
    RegionRayLabeler::FromPly(dir / "plain.ply");
    ADD_FAILURE() << "a mesh without regions was accepted";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("plain.ply"), std::string::npos) << e.what();
  }
  mesh.vertex_scalars["region"] = {1, 1, 9};
  EXPECT_THROW(RegionRayLabeler{mesh}, UserError);
}

}  // namespace
}  // namespace plantnerf::synth
