// Mesh readers: PLY (ascii and binary), OBJ and glTF (.glb / .gltf, through tinygltf), as the
// synth, mesh and viewer code read them. A mesh that loads is also checked for consistency, so an
// index the reader let through shows up as a finding here rather than later in a renderer.
#include "core/io/gltf_io.h"
#include "core/io/mesh_io.h"
#include "core/util/check.h"
#include "tests/fuzz/fuzz_targets.h"

namespace plantnerf::fuzz {
namespace {

// A loaded mesh must be self-consistent (TriangleMesh::IsConsistent: face indices in range, one
// entry per vertex in every per-vertex array). Throws InvariantError (a finding) otherwise.
void CheckMesh(const TriangleMesh& mesh) {
  std::string why;
  THROW_CHECK_MSG(mesh.IsConsistent(&why), "the reader returned an inconsistent mesh: {}", why);
}

}  // namespace

int FuzzPly(const uint8_t* data, size_t size) {
  QuietLogs();
  const std::filesystem::path file = ScratchDir("ply") / "mesh.ply";
  WriteBytes(file, {reinterpret_cast<const char*>(data), size});
  RunReader([&] { CheckMesh(ReadPly(file)); });
  return 0;
}

int FuzzObj(const uint8_t* data, size_t size) {
  QuietLogs();
  const std::filesystem::path file = ScratchDir("obj") / "mesh.obj";
  WriteBytes(file, {reinterpret_cast<const char*>(data), size});
  RunReader([&] {
    std::vector<std::string> names;
    TriangleMesh mesh = ReadObj(file, &names);
    CheckMesh(mesh);
    ObjectLabelsToOrganLabels(names, &mesh);
  });
  return 0;
}

int FuzzGltf(const uint8_t* data, size_t size) {
  QuietLogs();
  // Binary glTF starts with the magic "glTF"; anything else is read as a .gltf (JSON) file.
  const bool binary = size >= 4 && std::string_view(reinterpret_cast<const char*>(data), 4) == "glTF";
  const std::filesystem::path file = ScratchDir("gltf") / (binary ? "mesh.glb" : "mesh.gltf");
  WriteBytes(file, {reinterpret_cast<const char*>(data), size});
  RunReader([&] {
    Json extras;
    CheckMesh(ReadGltf(file, &extras));
  });
  return 0;
}

}  // namespace plantnerf::fuzz
