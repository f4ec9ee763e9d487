// glTF 2.0 binary export / import (issue 7, acceptance 1): every attribute round-trips through
// tinygltf, the file passes the Khronos glTF validator with no errors, bad files are UserErrors.
#include "core/io/gltf_io.h"

#include <gtest/gtest.h>

#include <cstdlib>

#include <cmath>
#include <fstream>

#include "core/util/check.h"
#include "core/util/file.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {

// An octahedron with colours, normals and two uncertainty scalars.
TriangleMesh Octahedron() {
  TriangleMesh mesh;
  mesh.vertices = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  mesh.faces = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (size_t v = 0; v < mesh.vertices.size(); ++v) {
    mesh.vertex_colors.emplace_back(0.1f * v, 0.5f, 1.0f - 0.1f * v);
    mesh.vertex_scalars["uncertainty_al"].push_back(0.01f * (v + 1));
    mesh.vertex_scalars["uncertainty_ep"].push_back(0.002f * (v + 3));
  }
  mesh.ComputeVertexNormals();
  return mesh;
}

std::filesystem::path ToolsDir() {
  // ctest gives the source tree (PLANTNERF_SOURCE_DIR); else tests/core/io/gltf_io_test.cc →
  // tests/tools (__FILE__ is relative when the compiler ran from the build folder).
  if (const char* source = std::getenv("PLANTNERF_SOURCE_DIR")) {
    return std::filesystem::path(source) / "tests" / "tools";
  }
  return std::filesystem::path(__FILE__).parent_path().parent_path().parent_path() / "tools";
}

TEST(GltfIo, AttributeNames) {
  EXPECT_EQ(GltfAttributeName("uncertainty_al"), "_UNCERTAINTY_AL");
  EXPECT_EQ(ScalarNameFromGltfAttribute("_UNCERTAINTY_EP"), "uncertainty_ep");
}

TEST(GltfIo, RoundTripKeepsEveryAttribute) {
  testing::TempDir dir;
  const TriangleMesh mesh = Octahedron();
  GltfWriteOptions options;
  options.units = "mm";
  options.up_axis = "+z";
  options.extras = {{"alpha", 0.1}, {"filtered", true}};
  WriteGlb(dir / "plant.glb", mesh, options);
  Json extras;
  const TriangleMesh back = ReadGltf(dir / "plant.glb", &extras);
  ASSERT_EQ(back.NumVertices(), mesh.NumVertices());
  ASSERT_EQ(back.NumFaces(), mesh.NumFaces());
  for (size_t f = 0; f < mesh.NumFaces(); ++f) EXPECT_EQ(back.faces[f], mesh.faces[f]);
  ASSERT_EQ(back.vertex_colors.size(), mesh.NumVertices());
  ASSERT_EQ(back.vertex_normals.size(), mesh.NumVertices());
  for (size_t v = 0; v < mesh.NumVertices(); ++v) {
    EXPECT_EQ(back.vertices[v], mesh.vertices[v]);
    EXPECT_EQ(back.vertex_colors[v], mesh.vertex_colors[v]);
    EXPECT_NEAR((back.vertex_normals[v] - mesh.vertex_normals[v]).norm(), 0.0f, 1e-6f);
  }
  ASSERT_EQ(back.vertex_scalars.size(), 2u);
  EXPECT_EQ(back.vertex_scalars.at("uncertainty_al"), mesh.vertex_scalars.at("uncertainty_al"));
  EXPECT_EQ(back.vertex_scalars.at("uncertainty_ep"), mesh.vertex_scalars.at("uncertainty_ep"));
  EXPECT_EQ(extras.at("units"), "mm");
  EXPECT_EQ(extras.at("up_axis"), "+z");
  EXPECT_EQ(extras.at("filtered"), true);
  EXPECT_NEAR(extras.at("alpha").get<double>(), 0.1, 1e-12);
  EXPECT_NEAR(back.Volume(), mesh.Volume(), 1e-6);
}

TEST(GltfIo, EmptyMeshWritesAReadableFile) {
  testing::TempDir dir;
  WriteGlb(dir / "empty.glb", TriangleMesh{});
  const TriangleMesh back = ReadGltf(dir / "empty.glb");
  EXPECT_EQ(back.NumFaces(), 0u);
}

TEST(GltfIo, BadFilesAreUserErrors) {
  testing::TempDir dir;
  EXPECT_THROW(ReadGltf(dir / "missing.glb"), UserError);
  WriteFileAtomic(dir / "junk.glb", "glTF but not really");
  EXPECT_THROW(ReadGltf(dir / "junk.glb"), UserError);
  TriangleMesh bad = Octahedron();
  bad.faces.emplace_back(0, 1, 99);
  EXPECT_THROW(WriteGlb(dir / "bad.glb", bad), UserError);
}

// The Khronos validator (npm gltf-validator, installed on demand under tests/tools) must report
// no errors, and must catch a broken file (so this test can fail).
TEST(GltfIo, PassesKhronosValidator) {
  const std::filesystem::path tools = ToolsDir();
  const testing::CommandResult install =
      testing::RunCommand("bash '" + (tools / "ensure_gltf_validator.sh").string() + "'");
  ASSERT_EQ(install.exit_code, 0) << "could not install the glTF validator: " << install.output;
  testing::TempDir dir;
  WriteGlb(dir / "plant.glb", Octahedron(), GltfWriteOptions{.units = "mm", .up_axis = "+z"});
  const std::string validate = "node '" + (tools / "validate_gltf.mjs").string() + "' ";
  const testing::CommandResult good = testing::RunCommand(validate + "'" + (dir / "plant.glb").string() + "'");
  EXPECT_EQ(good.exit_code, 0) << good.output;
  EXPECT_NE(good.output.find("\"errors\":0"), std::string::npos) << good.output;
  // A truncated copy must be rejected.
  const std::string bytes = ReadFileToString(dir / "plant.glb");
  WriteFileAtomic(dir / "truncated.glb", bytes.substr(0, bytes.size() - 40));
  const testing::CommandResult bad = testing::RunCommand(validate + "'" + (dir / "truncated.glb").string() + "'");
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
}

}  // namespace
}  // namespace plantnerf
