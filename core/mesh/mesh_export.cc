#include "core/mesh/mesh_export.h"

#include "core/io/gltf_io.h"
#include "core/io/mesh_io.h"
#include "core/util/file.h"
#include "core/util/output_paths.h"

namespace plantnerf::mesh {

void WriteMeshFiles(const std::filesystem::path& dir, const std::string& stem,
                    const TriangleMesh& mesh, const MeshExportOptions& options) {
  CreateDirectories(dir, "mesh folder");
  GltfWriteOptions gltf;
  gltf.units = options.units;
  gltf.up_axis = options.up_axis;
  gltf.extras = options.extras;
  gltf.extras["uncertainty"] =
      "_UNCERTAINTY_AL: aleatoric variance beta(x); _UNCERTAINTY_EP: epistemic variance over MC "
      "dropout passes (per colour channel, colour units^2)";
  WriteGlb(dir / (stem + ".glb"), mesh, gltf);
  PlyWriteOptions ply;
  ply.binary = true;
  ply.comments = {"UA-PlantNeRF mesh", "units " + options.units, "up_axis " + options.up_axis,
                  "uncertainty_al: aleatoric variance beta(x) (per colour channel, colour units^2)",
                  "uncertainty_ep: epistemic variance over MC dropout passes (per colour channel, colour units^2)"};
  WritePly(dir / (stem + ".ply"), mesh, ply);
}

}  // namespace plantnerf::mesh
