#include "core/mesh/mesh_topology.h"

#include <algorithm>
#include <numeric>

#include <fmt/format.h>

namespace plantnerf::mesh {
namespace {

int Find(std::vector<int>& parent, int x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];
    x = parent[x];
  }
  return x;
}

}  // namespace

std::vector<int> FaceComponents(const TriangleMesh& mesh, int* num_components) {
  const int nv = static_cast<int>(mesh.vertices.size());
  std::vector<int> parent(nv);
  std::iota(parent.begin(), parent.end(), 0);
  for (const auto& f : mesh.faces) {
    for (int k = 1; k < 3; ++k) {
      const int a = Find(parent, f[0]), b = Find(parent, f[k]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  }
  std::vector<int> root_id(nv, -1);
  std::vector<int> component(mesh.faces.size());
  int count = 0;
  for (size_t i = 0; i < mesh.faces.size(); ++i) {
    const int root = Find(parent, mesh.faces[i][0]);
    if (root_id[root] < 0) root_id[root] = count++;
    component[i] = root_id[root];
  }
  if (num_components) *num_components = count;
  return component;
}

bool ComponentFilterOptions::IsValid(std::string* error) const {
  if (min_faces < 0) {
    if (error) *error = fmt::format("min_faces must be >= 0 (got {})", min_faces);
    return false;
  }
  if (!(min_area_fraction >= 0.0 && min_area_fraction <= 1.0)) {
    if (error) *error = fmt::format("min_area_fraction must be in [0, 1] (got {})", min_area_fraction);
    return false;
  }
  return true;
}

TriangleMesh SubsetFaces(const TriangleMesh& mesh, const std::vector<bool>& keep) {
  TriangleMesh out;
  std::vector<int> remap(mesh.vertices.size(), -1);
  std::vector<int> kept_vertices;
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    if (!keep[f]) continue;
    Eigen::Vector3i face;
    for (int k = 0; k < 3; ++k) {
      int& r = remap[mesh.faces[f][k]];
      if (r < 0) {
        r = static_cast<int>(kept_vertices.size());
        kept_vertices.push_back(mesh.faces[f][k]);
      }
      face[k] = r;
    }
    out.faces.push_back(face);
    if (!mesh.face_labels.empty()) out.face_labels.push_back(mesh.face_labels[f]);
  }
  auto gather = [&](const auto& src, auto& dst) {
    if (src.empty()) return;
    dst.reserve(kept_vertices.size());
    for (int v : kept_vertices) dst.push_back(src[v]);
  };
  gather(mesh.vertices, out.vertices);
  gather(mesh.vertex_colors, out.vertex_colors);
  gather(mesh.vertex_normals, out.vertex_normals);
  gather(mesh.vertex_uvs, out.vertex_uvs);
  for (const auto& [name, values] : mesh.vertex_scalars) gather(values, out.vertex_scalars[name]);
  return out;
}

TriangleMesh RemoveSmallComponents(const TriangleMesh& mesh, const ComponentFilterOptions& options,
                                   ComponentFilterSummary* summary) {
  int n = 0;
  const std::vector<int> component = FaceComponents(mesh, &n);
  std::vector<int64_t> faces(n, 0);
  std::vector<double> area(n, 0.0);
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    ++faces[component[f]];
    area[component[f]] += mesh.FaceArea(f);
  }
  int largest = 0;
  for (int c = 1; c < n; ++c) {
    if (area[c] > area[largest]) largest = c;
  }
  std::vector<bool> keep_component(n, false);
  int kept = 0;
  for (int c = 0; c < n; ++c) {
    keep_component[c] = c == largest || (faces[c] >= options.min_faces &&
                                         area[c] >= options.min_area_fraction * area[largest]);
    kept += keep_component[c];
  }
  std::vector<bool> keep(mesh.faces.size());
  int64_t removed = 0;
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    keep[f] = keep_component[component[f]];
    removed += !keep[f];
  }
  if (summary) *summary = {n, kept, removed};
  return SubsetFaces(mesh, keep);
}

EdgeReport AnalyzeEdges(const TriangleMesh& mesh) {
  // Directed edges (a → b) as 64-bit keys; sort, then count per undirected edge.
  std::vector<std::pair<uint64_t, int>> edges;  // (undirected key, +1 if a < b else −1)
  edges.reserve(mesh.faces.size() * 3);
  EdgeReport report;
  for (const auto& f : mesh.faces) {
    if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]) ++report.degenerate_faces;
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = f[k], b = f[(k + 1) % 3];
      const uint64_t key = (static_cast<uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
      edges.emplace_back(key, a < b ? 1 : -1);
    }
  }
  std::sort(edges.begin(), edges.end());
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    int forward = 0, backward = 0;
    while (j < edges.size() && edges[j].first == edges[i].first) {
      (edges[j].second > 0 ? forward : backward)++;
      ++j;
    }
    const int uses = forward + backward;
    ++report.num_edges;
    if (uses == 1) ++report.boundary_edges;
    if (uses > 2) ++report.non_manifold_edges;
    if (uses == 2 && forward != 1) ++report.inconsistent_edges;
    i = j;
  }
  return report;
}

}  // namespace plantnerf::mesh
