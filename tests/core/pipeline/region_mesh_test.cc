// FindRegionMesh (core/pipeline/uncertainty_stage.h): the synth ground-truth mesh whose region
// labels go into the residual file is used only when the cameras are in its frame — beside the
// dataset's transforms.json, or in the folder the poses were imported from; never for COLMAP poses.
#include <gtest/gtest.h>

#include <filesystem>

#include "core/pipeline/uncertainty_stage.h"
#include "core/util/file.h"
#include "core/util/json.h"
#include "tests/testing.h"

namespace plantnerf::pipeline {
namespace {

TEST(FindRegionMesh, BesideTheDatasetOrWhereThePosesCameFrom) {
  testing::TempDir dir;
  namespace fs = std::filesystem;
  const fs::path synth = dir / "synth", project = dir / "project";
  WriteFileAtomic(synth / "gt_mesh.ply", "ply\n");
  EXPECT_EQ(FindRegionMesh(synth), synth / "gt_mesh.ply");
  // Imported poses (folder or file): the mesh of the source.
  WriteJsonFile(project / "poses" / "pose_summary.json",
                {{"method", "import"}, {"imported_from", synth.string()}});
  EXPECT_EQ(FindRegionMesh(project / "poses"), synth / "gt_mesh.ply");
  WriteJsonFile(project / "poses" / "pose_summary.json",
                {{"method", "import"}, {"imported_from", (synth / "gt_mesh.ply").string()}});
  EXPECT_EQ(FindRegionMesh(project / "poses"), synth / "gt_mesh.ply");
  // COLMAP poses are in another frame: no labels. Nor without a summary, or with a broken one.
  WriteJsonFile(project / "poses" / "pose_summary.json",
                {{"method", "colmap"}, {"imported_from", synth.string()}});
  EXPECT_TRUE(FindRegionMesh(project / "poses").empty());
  WriteFileAtomic(project / "poses" / "pose_summary.json", "{not json");
  EXPECT_TRUE(FindRegionMesh(project / "poses").empty());
  EXPECT_TRUE(FindRegionMesh(dir / "nothing").empty());
}

}  // namespace
}  // namespace plantnerf::pipeline
