#include "core/io/mesh_io.h"

#include <gtest/gtest.h>

#include "core/util/check.h"
#include "core/util/file.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {

TriangleMesh MakeMesh() {
  TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0.5f}};
  m.faces = {{0, 1, 2}, {0, 2, 3}};
  m.vertex_colors = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0.2f, 0.4f, 0.6f}};
  m.vertex_normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}, {0, 0.6f, 0.8f}};
  m.vertex_uvs = {{0, 0}, {1, 0}, {1, 1}, {0.25f, 0.75f}};
  m.face_labels = {1, 3};
  m.vertex_scalars["_UNCERTAINTY_AL"] = {0.1f, 0.2f, 0.3f, 0.4f};
  m.vertex_scalars["_UNCERTAINTY_EP"] = {1e-6f, 2.5f, -1.0f, 0.0f};
  return m;
}

void ExpectSame(const TriangleMesh& a, const TriangleMesh& b) {
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  EXPECT_EQ(a.faces, b.faces);
  EXPECT_EQ(a.face_labels, b.face_labels);
  for (size_t i = 0; i < a.vertices.size(); ++i) {
    EXPECT_EQ(a.vertices[i], b.vertices[i]);
    EXPECT_EQ(a.vertex_normals[i], b.vertex_normals[i]);
    EXPECT_EQ(a.vertex_uvs[i], b.vertex_uvs[i]);
    EXPECT_LT((a.vertex_colors[i] - b.vertex_colors[i]).cwiseAbs().maxCoeff(), 0.5f / 255);
  }
  ASSERT_EQ(a.vertex_scalars.size(), b.vertex_scalars.size());
  for (const auto& [name, values] : a.vertex_scalars) EXPECT_EQ(values, b.vertex_scalars.at(name)) << name;
}

TEST(MeshIo, PlyBinaryAndAsciiRoundTrip) {
  testing::TempDir dir;
  const TriangleMesh mesh = MakeMesh();
  for (bool binary : {true, false}) {
    PlyWriteOptions o;
    o.binary = binary;
    o.comments = {"units metres"};
    const auto path = dir / (binary ? "b.ply" : "a.ply");
    WritePly(path, mesh, o);
    ExpectSame(mesh, ReadPly(path));
    // Writing what was read gives the same bytes (lossless after the first colour quantisation).
    const auto again = dir / (binary ? "b2.ply" : "a2.ply");
    WritePly(again, ReadPly(path), o);
    EXPECT_EQ(ReadFileToString(path), ReadFileToString(again));
  }
}

TEST(MeshIo, PlyWithoutOptionalAttributes) {
  testing::TempDir dir;
  TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.faces = {{0, 1, 2}};
  WritePly(dir / "m.ply", m);
  const TriangleMesh r = ReadPly(dir / "m.ply");
  EXPECT_EQ(r.faces, m.faces);
  EXPECT_TRUE(r.vertex_colors.empty());
  EXPECT_TRUE(r.face_labels.empty());
  EXPECT_TRUE(r.vertex_scalars.empty());
}

TEST(MeshIo, PlyQuadsAreTriangulatedAndAlphaIgnored) {
  testing::TempDir dir;
  WriteFileAtomic(dir / "q.ply",
                  "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                  "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
                  "property uchar alpha\nelement face 1\nproperty list uchar int vertex_indices\n"
                  "end_header\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n1 1 0 0 0 255 255\n0 1 0 0 0 0 255\n"
                  "4 0 1 2 3\n");
  const TriangleMesh m = ReadPly(dir / "q.ply");
  ASSERT_EQ(m.NumFaces(), 2u);
  EXPECT_NEAR(m.Area(), 1.0, 1e-9);
  EXPECT_EQ(m.vertex_colors[1], Eigen::Vector3f(0, 1, 0));
  EXPECT_TRUE(m.vertex_scalars.empty());
}

TEST(MeshIo, MalformedPlyGivesUserErrors) {
  testing::TempDir dir;
  const std::string header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"empty", ""},
      {"not ply", "solid cube\n"},
      {"no end_header", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"},
      {"bad format", "ply\nformat gzip 1.0\nend_header\n"},
      {"truncated", header + std::string(20, '\0')},
      {"index out of range", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                             "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                             "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n"},
      {"bad number", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                     "property float z\nend_header\n0 zero 0\n"},
      {"no xyz", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float q\nend_header\n1\n"},
  };
  for (const auto& [name, content] : cases) {
    const auto path = dir / "bad.ply";
    WriteFileAtomic(path, content);
    try {
      ReadPly(path);
      ADD_FAILURE() << name << ": no error";
    } catch (const UserError& e) {
      EXPECT_NE(std::string(e.what()).find("bad.ply"), std::string::npos) << name << ": " << e.what();
    }
  }
  EXPECT_THROW(ReadPly(dir / "missing.ply"), UserError);
  TriangleMesh inconsistent = MakeMesh();
  inconsistent.face_labels.pop_back();
  EXPECT_THROW(WritePly(dir / "x.ply", inconsistent), UserError);
  EXPECT_FALSE(std::filesystem::exists(dir / "x.ply"));
}

TEST(MeshIo, ObjObjectsBecomeLabels) {
  testing::TempDir dir;
  WriteFileAtomic(dir / "p.obj",
                  "# test\nmtllib x.mtl\no leaf_plant\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                  "usemtl leaf\nf 1/1/1 2/2/2 3/3/3 4/4/4\no stem_plant.001\nv 0 0 1\nv 1 0 1\nv 0 1 1\n"
                  "f -3 -2 -1\no fruit\nf 5 6 7\n");
  std::vector<std::string> names;
  TriangleMesh m = ReadObj(dir / "p.obj", &names);
  ASSERT_EQ(names, (std::vector<std::string>{"leaf_plant", "stem_plant.001", "fruit"}));
  EXPECT_EQ(m.face_labels, (std::vector<int>{0, 0, 1, 2}));
  EXPECT_EQ(m.faces[2], Eigen::Vector3i(4, 5, 6));
  ObjectLabelsToOrganLabels(names, &m);
  EXPECT_EQ(m.face_labels, (std::vector<int>{1, 1, 2, 3}));
  EXPECT_EQ(OrganLabelFromName("pedicel_plant.003"), OrganLabel::kStem);
  EXPECT_EQ(OrganLabelFromName("Flower"), OrganLabel::kFruit);
  WriteFileAtomic(dir / "bad.obj", "v 0 0 0\nf 1 2 3\n");
  EXPECT_THROW(ReadObj(dir / "bad.obj"), UserError);
  WriteFileAtomic(dir / "bad2.obj", "v 0 0\n");
  EXPECT_THROW(ReadObj(dir / "bad2.obj"), UserError);
}

TEST(MeshIo, RomiVirtualGroundTruthObj) {
  PLANTNERF_SHARED_DATA_OR_SKIP(data, "romi-arabidopsis-virtual");
  std::filesystem::path obj;
  for (const auto& e : std::filesystem::recursive_directory_iterator(data)) {
    if (e.path().extension() == ".obj") obj = e.path();
  }
  ASSERT_FALSE(obj.empty());
  std::vector<std::string> names;
  TriangleMesh m = ReadObj(obj, &names);
  EXPECT_EQ(m.NumVertices(), 31411u);
  EXPECT_EQ(names.size(), 4u);
  ObjectLabelsToOrganLabels(names, &m);
  int leaf = 0;
  for (int l : m.face_labels) leaf += l == static_cast<int>(OrganLabel::kLeaf);
  EXPECT_GT(leaf, 1000);
}

TEST(MeshIo, SorghumAsciiPly) {
  PLANTNERF_SHARED_DATA_OR_SKIP(data, "mccormick-sorghum-mesh");
  const TriangleMesh m = ReadPly(data / "segmentedMesh.ply");
  EXPECT_EQ(m.NumVertices(), 31873u);
  EXPECT_EQ(m.NumFaces(), 63742u);
  EXPECT_EQ(m.vertex_colors.size(), m.NumVertices());
  EXPECT_NEAR(m.BoundingBox().max().z(), 729, 1.0);
}

}  // namespace
}  // namespace plantnerf
