// glTF 2.0 binary (.glb) export and import of triangle meshes through tinygltf (Debian's
// libtinygltf-dev). One mesh, one primitive (triangles, uint32 indices) with
//   POSITION (float vec3, with min/max), NORMAL (float vec3, unit), COLOR_0 (float vec3 in [0,1])
// and every TriangleMesh::vertex_scalars entry as a custom SCALAR float attribute named
// "_" + upper-case name (the glTF spec asks custom attributes to start with an underscore):
// vertex scalar "uncertainty_al" ↔ attribute "_UNCERTAINTY_AL". Reading maps them back
// (strip the underscore, lower-case). Units and axes go into asset.extras, which viewers ignore
// and our reader returns. No images or textures are written or read.
#pragma once

#include <filesystem>
#include <string>

#include "core/geometry/triangle_mesh.h"
#include "core/util/json.h"

namespace plantnerf {

// What WriteGlb puts into the file besides the mesh.
struct GltfWriteOptions {
  std::string units = "unknown";     // length unit of the positions ("mm", "m", "unit box", …)
  std::string up_axis = "unknown";   // world up axis of the positions, e.g. "+z", "-y"
  std::string generator = "UA-PlantNeRF";  // asset.generator
  Json extras = Json::object();      // more keys for asset.extras (merged after units / axes)
  bool write_normals = true;         // write NORMAL when the mesh has normals
};

// The glTF attribute name of a vertex scalar: "_" + upper-case ("uncertainty_al" → "_UNCERTAINTY_AL").
std::string GltfAttributeName(const std::string& scalar_name);
// The vertex scalar name of a custom glTF attribute: strips "_" and lower-cases.
std::string ScalarNameFromGltfAttribute(const std::string& attribute);

// Writes `mesh` as a binary glTF file, atomically. Vertex colours are clamped to [0, 1] and
// normals re-normalised (the validator requires both). A mesh without faces gives a valid file
// with an empty scene node. Throws UserError when the mesh is inconsistent or the file cannot be
// written.
void WriteGlb(const std::filesystem::path& path, const TriangleMesh& mesh,
              const GltfWriteOptions& options = {});

// Reads the first primitive of the first mesh of a .glb or .gltf file: positions, indices,
// NORMAL, COLOR_0 (float, or normalised unsigned byte / short; vec3 or vec4), every custom SCALAR
// float attribute (as vertex scalars). asset.extras goes to `asset_extras` (if not null).
// Throws UserError naming the file when it is missing, malformed or not a triangle mesh.
TriangleMesh ReadGltf(const std::filesystem::path& path, Json* asset_extras = nullptr);

}  // namespace plantnerf
