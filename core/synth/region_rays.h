// Region labels of rays (paper Table 11 per pixel): which region (core/synth/regions.h) of the
// ground-truth mesh each ray sees first. The uncertainty stage labels the held-out pixels of a
// synth plant this way, from the plant's gt_mesh.ply (vertex scalar "region", written by
// `plantnerf synth`), so that the residual file carries a region per ray.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <vector>

#include "core/geometry/triangle_mesh.h"

namespace plantnerf::synth {

class MeshBvh;

// Casts rays against a mesh with per-vertex region labels.
class RegionRayLabeler {
 public:
  // `mesh` needs the vertex scalar "region" (RegionLabel values); UserError otherwise, or for a
  // mesh without faces.
  explicit RegionRayLabeler(TriangleMesh mesh);
  ~RegionRayLabeler();
  RegionRayLabeler(RegionRayLabeler&&) noexcept;
  RegionRayLabeler& operator=(RegionRayLabeler&&) noexcept;

  // Reads a PLY written by `plantnerf synth` (gt_mesh.ply). UserError naming the file when it
  // cannot be read or has no "region" vertex scalar.
  static RegionRayLabeler FromPly(const std::filesystem::path& path);

  // One label per ray (origins and unit directions n×3, in the mesh's world frame): the region
  // of the vertex of the first hit face with the largest barycentric weight; 0 (none) for a
  // ray that misses the mesh.
  std::vector<uint8_t> Label(const float* origins, const float* directions, int64_t n) const;

 private:
  std::unique_ptr<TriangleMesh> mesh_;
  std::unique_ptr<MeshBvh> bvh_;
  std::vector<uint8_t> vertex_regions_;
};

}  // namespace plantnerf::synth
