// Mesh files: PLY (binary little-endian and ASCII; read and write) with per-vertex colour,
// normals, texture coordinates, named float scalars and per-face integer labels, and Wavefront OBJ
// (read) where each object / group becomes a face label. CloudCompare and MeshLab read our PLYs.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/geometry/triangle_mesh.h"

namespace plantnerf {

// How WritePly encodes the file.
struct PlyWriteOptions {
  bool binary = true;           // binary_little_endian (true) or ascii (false)
  bool write_normals = true;    // write nx ny nz when the mesh has normals
  bool write_uvs = true;        // write s t when the mesh has texture coordinates
  std::string face_label_name = "label";  // name of the per-face int property (when labelled)
  std::vector<std::string> comments;      // extra `comment` lines (units, axes, provenance)
};

// Writes `mesh` as PLY, atomically. Colours are stored as uchar red/green/blue (quantised to
// 1/255), scalars as float properties named by their map key, face labels as an int property.
// Throws UserError when the mesh is inconsistent or the file cannot be written.
void WritePly(const std::filesystem::path& path, const TriangleMesh& mesh,
              const PlyWriteOptions& options = {});

// Reads a PLY file (ascii, binary_little_endian or binary_big_endian). Recognised vertex
// properties: x y z, nx ny nz, red green blue (integer types are scaled by 1/255), s t / u v /
// texture_u texture_v; every other vertex property becomes a vertex scalar. Polygons are
// triangulated as fans. A face property named `label` (or `face_label_name`) fills face_labels.
// Throws UserError naming the file and the problem for malformed or truncated files.
TriangleMesh ReadPly(const std::filesystem::path& path,
                     const std::string& face_label_name = "label");

// Reads a Wavefront OBJ file: `v`, `vt`, `vn`, `f` (polygons fan-triangulated, negative indices
// allowed), `o` / `g`. face_labels holds the 0-based index of the object each face belongs to;
// the names are returned in `object_names` (if not null), in order of first appearance. Faces
// before any `o`/`g` line belong to object 0, named "default". Vertex colours (`v x y z r g b`)
// are read when present on every vertex. Throws UserError on malformed input.
TriangleMesh ReadObj(const std::filesystem::path& path,
                     std::vector<std::string>* object_names = nullptr);

// Maps an object or material name to an OrganLabel by keyword (case-insensitive): "leaf" → leaf;
// "stem", "petiole", "pedicel", "branch" → stem; "fruit", "flower" → fruit; else background.
OrganLabel OrganLabelFromName(const std::string& name);

// Replaces object-index face labels (as produced by ReadObj) by organ labels derived from
// the object names with OrganLabelFromName.
void ObjectLabelsToOrganLabels(const std::vector<std::string>& object_names, TriangleMesh* mesh);

}  // namespace plantnerf
