#include "core/mesh/traits.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

#include "core/mesh/convex_hull.h"
#include "core/mesh/mesh_topology.h"

namespace plantnerf::mesh {
namespace {

Json Vec(const Eigen::Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); }

}  // namespace

UpAxis EstimateUpAxis(const std::vector<Eigen::Vector3d>& centers,
                      const std::vector<Eigen::Vector3d>& ups) {
  UpAxis result;
  Eigen::Vector3d mean_up = Eigen::Vector3d::Zero();
  for (const auto& u : ups) mean_up += u;
  if (centers.size() >= 3) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& c : centers) mean += c;
    mean /= static_cast<double>(centers.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto& c : centers) cov += (c - mean) * (c - mean).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);
    const Eigen::Vector3d ev = solver.eigenvalues();  // ascending
    // A plane needs two clearly non-zero spreads; the normal is the smallest direction.
    if (ev(1) > 1e-6 * ev(2) && ev(2) > 0) {
      Eigen::Vector3d normal = solver.eigenvectors().col(0).normalized();
      if (normal.dot(mean_up) < 0) normal = -normal;
      result.up_in_world = normal;
      result.source = "camera orbit normal";
      return result;
    }
  }
  if (mean_up.norm() > 0) {
    result.up_in_world = mean_up.normalized();
    result.source = "camera up vectors";
  }
  return result;
}

Json PlantTraits::ToJson() const {
  return {{"height", height},
          {"hull_volume", hull_volume},
          {"surface_area", surface_area},
          {"bbox_min_in_world", Vec(bbox_min_in_world)},
          {"bbox_max_in_world", Vec(bbox_max_in_world)},
          {"num_vertices", num_vertices},
          {"num_faces", num_faces},
          {"components", components}};
}

PlantTraits ComputeTraits(const TriangleMesh& mesh, const UpAxis& up, double units_per_world) {
  PlantTraits t;
  t.num_vertices = static_cast<int64_t>(mesh.NumVertices());
  t.num_faces = static_cast<int64_t>(mesh.NumFaces());
  if (mesh.faces.empty()) return t;
  // Only vertices used by faces count.
  std::vector<char> used(mesh.NumVertices(), 0);
  for (const auto& f : mesh.faces) used[f[0]] = used[f[1]] = used[f[2]] = 1;
  std::vector<Eigen::Vector3f> points;
  double lo = INFINITY, hi = -INFINITY;
  Eigen::Vector3d bmin = Eigen::Vector3d::Constant(INFINITY), bmax = -bmin;
  for (size_t v = 0; v < mesh.NumVertices(); ++v) {
    if (!used[v]) continue;
    const Eigen::Vector3d x = mesh.vertices[v].cast<double>();
    points.push_back(mesh.vertices[v]);
    const double h = x.dot(up.up_in_world);
    lo = std::min(lo, h);
    hi = std::max(hi, h);
    bmin = bmin.cwiseMin(x);
    bmax = bmax.cwiseMax(x);
  }
  const double s = units_per_world;
  t.height = (hi - lo) * s;
  t.surface_area = mesh.Area() * s * s;
  t.hull_volume = std::abs(ConvexHull(points).Volume()) * s * s * s;
  t.bbox_min_in_world = bmin;
  t.bbox_max_in_world = bmax;
  FaceComponents(mesh, &t.components);
  return t;
}

Json TraitsReport(const PlantTraits& filtered, const PlantTraits& unfiltered, const UpAxis& up,
                  const std::string& units) {
  auto range = [](double a, double b) { return Json::array({std::min(a, b), std::max(a, b)}); };
  return {{"units", units},
          {"area_units", units + "^2"},
          {"volume_units", units + "^3"},
          {"up_in_world", Vec(up.up_in_world)},
          {"up_axis_source", up.source},
          {"filtered", filtered.ToJson()},
          {"unfiltered", unfiltered.ToJson()},
          {"range",
           {{"height", range(filtered.height, unfiltered.height)},
            {"hull_volume", range(filtered.hull_volume, unfiltered.hull_volume)},
            {"surface_area", range(filtered.surface_area, unfiltered.surface_area)}}},
          {"note", "bounding boxes are in world units; height, area and volume in `units`; the "
                   "range spans the uncertainty-filtered and the unfiltered mesh"}};
}

}  // namespace plantnerf::mesh
