// bench_mesh: geometry of a reconstructed mesh against a ground-truth mesh (issue 7, docs/results.md
// "Meshes, traits and guidance"). Prints one JSON object:
//   metrics  — Chamfer / F-score (core/eval/point_metrics.h) on area-uniform surface samples;
//   traits   — height, hull volume, area, bbox of both meshes (core/mesh/traits.h, given up axis);
//   regions  — per GT region (synth "region" vertex scalar, or organ labels from the OBJ objects
//              of a ROMI mesh): reconstructed vertices assigned to the region of the nearest GT
//              vertex, their mean U_al / U_ep (vertex scalars of plantnerf mesh output) and mean
//              distance to the GT vertices (accuracy), and the GT vertices' mean distance to the
//              reconstruction (completeness) — the per-region table of paper Table 11.
//
//   bench_mesh --rec plant.ply --gt gt_mesh.ply [--tau 0.01 | --tau-fraction 0.01] [--samples N]
//              [--up 0,0,1] [--seed 1] [--gt-yup]
// --gt-yup: the GT is a Y-up export (Blender's OBJ default, e.g. ROMI's VirtualPlant.obj) of a
// Z-up world; it is rotated back, world = (x, −z, y).
// --tau-fraction sets τ to this fraction of the GT bounding-box diagonal (scene-scaled).
#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "core/eval/point_metrics.h"
#include "core/io/mesh_io.h"
#include "core/mesh/extract.h"
#include "core/mesh/traits.h"
#include "core/synth/regions.h"
#include "core/util/check.h"
#include "core/util/json.h"
#include "core/util/threads.h"

namespace plantnerf {
namespace {

TriangleMesh ReadAny(const std::filesystem::path& path) {
  if (path.extension() == ".obj") {
    std::vector<std::string> names;
    TriangleMesh mesh = ReadObj(path, &names);
    ObjectLabelsToOrganLabels(names, &mesh);
    return mesh;
  }
  return ReadPly(path);
}

// Per-vertex region names of the GT mesh: the synth "region" scalar, else organ face labels.
std::vector<std::string> VertexRegions(const TriangleMesh& gt) {
  std::vector<std::string> out(gt.vertices.size(), "none");
  const auto it = gt.vertex_scalars.find("region");
  if (it != gt.vertex_scalars.end()) {
    for (size_t v = 0; v < out.size(); ++v) {
      out[v] = synth::RegionName(static_cast<synth::RegionLabel>(static_cast<int>(std::lround(it->second[v]))));
    }
    return out;
  }
  if (gt.face_labels.size() == gt.faces.size()) {
    static const char* kOrgan[] = {"background", "leaf", "stem", "fruit_flower"};
    for (size_t f = 0; f < gt.faces.size(); ++f) {
      const int label = std::clamp(gt.face_labels[f], 0, 3);
      for (int k = 0; k < 3; ++k) out[gt.faces[f][k]] = kOrgan[label];
    }
  }
  return out;
}

Eigen::Vector3d ParseVec(const std::string& s) {
  Eigen::Vector3d v;
  if (std::sscanf(s.c_str(), "%lf,%lf,%lf", &v.x(), &v.y(), &v.z()) != 3) {
    throw UserError("--up", "not three comma-separated numbers", s, "e.g. 0,0,1");
  }
  return v.normalized();
}

int Main(int argc, char** argv) {
  std::string rec_path, gt_path, up_text = "0,0,1";
  double tau = 0.0, tau_fraction = 0.01;
  int64_t samples = 200000;
  uint64_t seed = 1;
  bool gt_yup = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw UserError(a, "needs a value");
      return argv[++i];
    };
    if (a == "--rec") rec_path = next();
    else if (a == "--gt") gt_path = next();
    else if (a == "--tau") tau = std::stod(next());
    else if (a == "--tau-fraction") tau_fraction = std::stod(next());
    else if (a == "--samples") samples = std::stoll(next());
    else if (a == "--up") up_text = next();
    else if (a == "--seed") seed = std::stoull(next());
    else if (a == "--gt-yup") gt_yup = true;
    else throw UserError(a, "unknown option", a, "--rec, --gt, --tau, --tau-fraction, --samples, --up, --seed, --gt-yup");
  }
  if (rec_path.empty() || gt_path.empty()) throw UserError("bench_mesh", "--rec and --gt are required");
  const TriangleMesh rec = ReadAny(rec_path);
  TriangleMesh gt = ReadAny(gt_path);
  if (gt_yup) {
    for (auto& v : gt.vertices) v = Eigen::Vector3f(v.x(), -v.z(), v.y());
  }
  ThreadPool pool(0);
  mesh::UpAxis up;
  up.up_in_world = ParseVec(up_text);
  const Eigen::AlignedBox3f gt_box = gt.BoundingBox();
  const double diagonal = (gt_box.max() - gt_box.min()).norm();
  eval::PointMetricOptions options;
  options.threshold = tau > 0 ? tau : tau_fraction * diagonal;
  Json out;
  out["rec"] = rec_path;
  out["gt"] = gt_path;
  out["gt_bbox_diagonal"] = diagonal;
  out["samples"] = samples;
  const mesh::PlantTraits gt_traits = mesh::ComputeTraits(gt, up);
  out["traits_gt"] = gt_traits.ToJson();
  if (rec.faces.empty()) {
    out["metrics"] = nullptr;
    out["message"] = "empty reconstruction";
    std::printf("%s\n", out.dump(2).c_str());
    return 0;
  }
  const auto rec_pts = eval::SampleSurface(rec.vertices, rec.faces, samples, seed, rec_path);
  const auto gt_pts = eval::SampleSurface(gt.vertices, gt.faces, samples, seed + 1, gt_path);
  const eval::PointMetrics m = eval::ComparePointSets(rec_pts, gt_pts, options, &pool);
  out["metrics"] = {{"accuracy", m.accuracy}, {"completeness", m.completeness}, {"chamfer", m.chamfer},
                    {"precision", m.precision}, {"recall", m.recall}, {"f_score", m.f_score},
                    {"threshold", m.threshold}};
  out["traits_rec"] = mesh::ComputeTraits(rec, up).ToJson();

  // Per-region table.
  const std::vector<std::string> gt_region = VertexRegions(gt);
  const eval::PointIndex gt_index(gt.vertices);
  const eval::PointIndex rec_index(rec.vertices);
  const auto al = rec.vertex_scalars.find(mesh::kUncertaintyAl);
  const auto ep = rec.vertex_scalars.find(mesh::kUncertaintyEp);
  struct Acc {
    int64_t n_rec = 0, n_gt = 0;
    double u_al = 0, u_ep = 0, accuracy = 0, completeness = 0;
  };
  std::map<std::string, Acc> regions;
  for (size_t v = 0; v < rec.vertices.size(); ++v) {
    const int64_t g = gt_index.NearestIndex(rec.vertices[v]);
    Acc& a = regions[gt_region[g]];
    ++a.n_rec;
    a.accuracy += (gt.vertices[g] - rec.vertices[v]).norm();
    if (al != rec.vertex_scalars.end()) a.u_al += al->second[v];
    if (ep != rec.vertex_scalars.end()) a.u_ep += ep->second[v];
  }
  for (size_t g = 0; g < gt.vertices.size(); ++g) {
    Acc& a = regions[gt_region[g]];
    ++a.n_gt;
    a.completeness += rec_index.NearestDistance(gt.vertices[g]);
  }
  Json jr = Json::object();
  for (const auto& [name, a] : regions) {
    jr[name] = {{"rec_vertices", a.n_rec}, {"gt_vertices", a.n_gt},
                {"mean_u_al", a.n_rec ? a.u_al / a.n_rec : 0.0}, {"mean_u_ep", a.n_rec ? a.u_ep / a.n_rec : 0.0},
                {"accuracy", a.n_rec ? a.accuracy / a.n_rec : 0.0},
                {"completeness", a.n_gt ? a.completeness / a.n_gt : 0.0}};
  }
  out["regions"] = jr;
  std::printf("%s\n", out.dump(2).c_str());
  return 0;
}

}  // namespace
}  // namespace plantnerf

int main(int argc, char** argv) {
  try {
    return plantnerf::Main(argc, argv);
  } catch (const plantnerf::UserError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
