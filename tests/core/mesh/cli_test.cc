// `plantnerf mesh` / `plantnerf guide` reject bad input with a UserError (exit 1) that names the
// file or option, and never crash.
#include <gtest/gtest.h>

#include "tests/testing.h"

namespace plantnerf {
namespace {

TEST(MeshCli, MissingCheckpointIsAUserError) {
  testing::TempDir dir;
  const auto mesh = testing::RunPlantnerf("mesh '" + dir.path().string() + "'");
  EXPECT_EQ(mesh.exit_code, 1) << mesh.output;
  EXPECT_NE(mesh.output.find("checkpoint.bin"), std::string::npos) << mesh.output;
  const auto guide = testing::RunPlantnerf("guide '" + dir.path().string() + "'");
  EXPECT_EQ(guide.exit_code, 1) << guide.output;
  EXPECT_NE(guide.output.find("checkpoint.bin"), std::string::npos) << guide.output;
  EXPECT_TRUE(testing::ListFiles(dir.path()).empty());  // nothing half-written
}

TEST(MeshCli, BadOptionsNameTheOption) {
  testing::TempDir dir;
  const auto alpha = testing::RunPlantnerf("mesh '" + dir.path().string() + "' --alpha 2");
  EXPECT_EQ(alpha.exit_code, 1) << alpha.output;
  EXPECT_NE(alpha.output.find("--alpha"), std::string::npos) << alpha.output;
  const auto bins = testing::RunPlantnerf("guide '" + dir.path().string() + "' --azimuth-bins 1");
  EXPECT_EQ(bins.exit_code, 1) << bins.output;
  EXPECT_NE(bins.output.find("azimuth_bins"), std::string::npos) << bins.output;
}

}  // namespace
}  // namespace plantnerf
