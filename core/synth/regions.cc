#include "core/synth/regions.h"

#include <fmt/format.h>

#include <cmath>

#include "core/synth/mesh_bvh.h"
#include "core/synth/plant.h"
#include "core/util/check.h"
#include "core/util/threads.h"

namespace plantnerf::synth {

std::string RegionName(RegionLabel label) {
  switch (label) {
    case RegionLabel::kNone: return "none";
    case RegionLabel::kLeafSurface: return "leaf_surface";
    case RegionLabel::kLeafEdge: return "leaf_edge";
    case RegionLabel::kStem: return "stem";
    case RegionLabel::kFruit: return "fruit_flower";
    case RegionLabel::kOccluded: return "occluded";
  }
  return "none";
}

bool RegionOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (!(edge_distance_m >= 0) || !std::isfinite(edge_distance_m)) return fail(fmt::format("edge_distance_m must be >= 0 (got {})", edge_distance_m));
  if (min_views < 1) return fail(fmt::format("min_views must be >= 1 (got {})", min_views));
  if (!(depth_tolerance > 0 && depth_tolerance < 0.5)) return fail(fmt::format("depth_tolerance must be in (0, 0.5) (got {})", depth_tolerance));
  return true;
}

RegionLabels ComputeRegionLabels(const TriangleMesh& mesh, const Camera& camera,
                                 const std::vector<Rigid3>& cams_from_world,
                                 const RegionOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("region options", error);
  THROW_CHECK(mesh.IsConsistent());
  const size_t nv = mesh.NumVertices();
  std::vector<int> organ(nv, 0);
  for (size_t f = 0; f < mesh.face_labels.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      int& o = organ[mesh.faces[f][k]];
      if (o == 0) o = mesh.face_labels[f];
    }
  }
  const auto edge_it = mesh.vertex_scalars.find(kEdgeDistanceScalar);
  const std::vector<float>* edge = edge_it == mesh.vertex_scalars.end() ? nullptr : &edge_it->second;

  RegionLabels out;
  out.views_seen.assign(nv, 0);
  const MeshBvh bvh(mesh);
  std::vector<Eigen::Vector3d> centres;
  for (const auto& c : cams_from_world) centres.push_back(CameraCenterInWorld(c));
  ThreadPool pool(options.num_threads);
  pool.ParallelFor(0, static_cast<int64_t>(nv), [&](int64_t begin, int64_t end, int) {
    for (int64_t v = begin; v < end; ++v) {
      const Eigen::Vector3d x = mesh.vertices[v].cast<double>();
      int seen = 0;
      for (size_t c = 0; c < cams_from_world.size(); ++c) {
        const Eigen::Vector3d x_in_cam = cams_from_world[c] * x;
        if (x_in_cam.z() <= 1e-9) continue;
        const Eigen::Vector2d px = camera.Project(x_in_cam);
        if (!(px.x() >= 0 && px.y() >= 0 && px.x() < camera.width && px.y() < camera.height)) continue;
        const Eigen::Vector3d to = x - centres[c];
        const double dist = to.norm();
        Ray ray;
        ray.origin = centres[c].cast<float>();
        ray.direction = (to / dist).cast<float>();
        const float t_max = static_cast<float>(dist * (1.0 - options.depth_tolerance));
        if (!bvh.Occluded(ray, 0.0f, t_max)) ++seen;
      }
      out.views_seen[v] = seen;
    }
  });
  out.labels.assign(nv, RegionLabel::kNone);
  out.counts.assign(6, 0);
  for (size_t v = 0; v < nv; ++v) {
    RegionLabel label = RegionLabel::kNone;
    switch (static_cast<OrganLabel>(organ[v])) {
      case OrganLabel::kLeaf:
        label = (edge && (*edge)[v] <= options.edge_distance_m) ? RegionLabel::kLeafEdge
                                                                : RegionLabel::kLeafSurface;
        break;
      case OrganLabel::kStem: label = RegionLabel::kStem; break;
      case OrganLabel::kFruit: label = RegionLabel::kFruit; break;
      default: break;
    }
    if (label != RegionLabel::kNone && out.views_seen[v] < options.min_views) label = RegionLabel::kOccluded;
    out.labels[v] = label;
    ++out.counts[static_cast<int>(label)];
  }
  return out;
}

}  // namespace plantnerf::synth
