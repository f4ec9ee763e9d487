#include "core/synth/region_rays.h"

#include <fmt/format.h>

#include <cmath>

#include "core/io/mesh_io.h"
#include "core/synth/mesh_bvh.h"
#include "core/synth/regions.h"
#include "core/util/check.h"

namespace plantnerf::synth {

RegionRayLabeler::RegionRayLabeler(TriangleMesh mesh)
    : mesh_(std::make_unique<TriangleMesh>(std::move(mesh))) {
  const auto it = mesh_->vertex_scalars.find("region");
  if (it == mesh_->vertex_scalars.end() || it->second.size() != mesh_->NumVertices()) {
    throw UserError("region mesh", "no per-vertex \"region\" scalar", "",
                    "a gt_mesh.ply written by plantnerf synth");
  }
  if (mesh_->NumFaces() == 0) throw UserError("region mesh", "mesh has no faces", "0", "≥ 1 face");
  vertex_regions_.reserve(it->second.size());
  for (float r : it->second) {
    const long v = std::lround(r);
    if (!std::isfinite(r) || v < 0 || v > static_cast<long>(RegionLabel::kOccluded)) {
      throw UserError("region mesh", "region label out of range", fmt::format("{}", r),
                      "0 … 5 (core/synth/regions.h)");
    }
    vertex_regions_.push_back(static_cast<uint8_t>(v));
  }
  bvh_ = std::make_unique<MeshBvh>(*mesh_);
}

RegionRayLabeler::~RegionRayLabeler() = default;
RegionRayLabeler::RegionRayLabeler(RegionRayLabeler&&) noexcept = default;
RegionRayLabeler& RegionRayLabeler::operator=(RegionRayLabeler&&) noexcept = default;

RegionRayLabeler RegionRayLabeler::FromPly(const std::filesystem::path& path) {
  TriangleMesh mesh = ReadPly(path);
  try {
    return RegionRayLabeler(std::move(mesh));
  } catch (const UserError& e) {
    throw UserError(path.string(), e.what(), "", "a gt_mesh.ply with a \"region\" vertex scalar");
  }
}

std::vector<uint8_t> RegionRayLabeler::Label(const float* origins, const float* directions,
                                             int64_t n) const {
  std::vector<uint8_t> labels(static_cast<size_t>(n), 0);
  for (int64_t i = 0; i < n; ++i) {
    Ray ray;
    ray.origin = Eigen::Vector3f(origins[3 * i], origins[3 * i + 1], origins[3 * i + 2]);
    ray.direction = Eigen::Vector3f(directions[3 * i], directions[3 * i + 1], directions[3 * i + 2]);
    const RayHit hit = bvh_->Intersect(ray);
    if (!hit.hit) continue;
    const Eigen::Vector3i& f = mesh_->faces[hit.face];
    const float w0 = 1.0f - hit.u - hit.v;
    const int corner = (w0 >= hit.u && w0 >= hit.v) ? 0 : (hit.u >= hit.v ? 1 : 2);
    labels[i] = vertex_regions_[f[corner]];
  }
  return labels;
}

}  // namespace plantnerf::synth
