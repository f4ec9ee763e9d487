// Writes a plant mesh as glTF binary (tinygltf) and binary PLY with the per-vertex uncertainty
// scalars. PLY: float vertex properties `uncertainty_al` and `uncertainty_ep`
// next to x y z, nx ny nz, red green blue (uchar) — CloudCompare lists them as scalar fields and
// MeshLab as per-vertex quality/attributes. glb: attributes `_UNCERTAINTY_AL`, `_UNCERTAINTY_EP`
// (SCALAR float), COLOR_0, NORMAL. Units and the up axis are in PLY `comment` lines and in the
// glb's asset.extras.
#pragma once

#include <filesystem>
#include <string>

#include "core/geometry/triangle_mesh.h"
#include "core/util/json.h"

namespace plantnerf::mesh {

// Metadata written with the mesh.
struct MeshExportOptions {
  std::string units = "unknown";    // length unit of the vertex positions ("mm", "m", …)
  std::string up_axis = "unknown";  // up direction in world, e.g. "+z" or "[0.01, -0.99, 0.1]"
  Json extras = Json::object();     // more provenance (q̂, α, filter factor…) for the glb
};

// Writes `<dir>/<stem>.glb` and `<dir>/<stem>.ply` atomically (creates `dir`). Throws UserError
// when the mesh is inconsistent or the files cannot be written.
void WriteMeshFiles(const std::filesystem::path& dir, const std::string& stem,
                    const TriangleMesh& mesh, const MeshExportOptions& options);

}  // namespace plantnerf::mesh
