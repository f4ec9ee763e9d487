#include "core/mesh/convex_hull.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace plantnerf::mesh {
namespace {

struct HullFace {
  int a, b, c;
  Eigen::Vector3d normal;  // unit, outward
  double offset;           // normal · x for x on the face
  bool alive = true;
};

HullFace MakeFace(const std::vector<Eigen::Vector3d>& p, int a, int b, int c) {
  HullFace f{a, b, c, Eigen::Vector3d::Zero(), 0.0};
  const Eigen::Vector3d n = (p[b] - p[a]).cross(p[c] - p[a]);
  const double len = n.norm();
  f.normal = len > 0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
  f.offset = f.normal.dot(p[a]);
  return f;
}

}  // namespace

TriangleMesh ConvexHull(const std::vector<Eigen::Vector3f>& points_in) {
  TriangleMesh hull;
  const int n = static_cast<int>(points_in.size());
  if (n < 4) return hull;
  std::vector<Eigen::Vector3d> p(n);
  for (int i = 0; i < n; ++i) p[i] = points_in[i].cast<double>();
  // Initial tetrahedron: extreme x, farthest from it, farthest from the line, from the plane.
  int i0 = 0, i1 = 0;
  for (int i = 1; i < n; ++i) {
    if (p[i].x() < p[i0].x()) i0 = i;
    if (p[i].x() > p[i1].x()) i1 = i;
  }
  double scale = 0.0;
  for (int i = 0; i < n; ++i) scale = std::max(scale, (p[i] - p[i0]).norm());
  if (scale == 0.0) return hull;
  const double eps = 1e-10 * scale;
  if ((p[i1] - p[i0]).norm() <= eps) {
    for (int i = 0; i < n; ++i) {
      if ((p[i] - p[i0]).norm() > (p[i1] - p[i0]).norm()) i1 = i;
    }
  }
  const Eigen::Vector3d axis = (p[i1] - p[i0]).normalized();
  int i2 = -1;
  double best = eps;
  for (int i = 0; i < n; ++i) {
    const double d = ((p[i] - p[i0]) - axis * axis.dot(p[i] - p[i0])).norm();
    if (d > best) best = d, i2 = i;
  }
  if (i2 < 0) return hull;
  const Eigen::Vector3d plane = (p[i1] - p[i0]).cross(p[i2] - p[i0]).normalized();
  int i3 = -1;
  best = eps * 10;
  for (int i = 0; i < n; ++i) {
    const double d = std::abs(plane.dot(p[i] - p[i0]));
    if (d > best) best = d, i3 = i;
  }
  if (i3 < 0) return hull;
  if (plane.dot(p[i3] - p[i0]) > 0) std::swap(i1, i2);  // make (i0,i1,i2) face away from i3
  std::vector<HullFace> faces = {MakeFace(p, i0, i1, i2), MakeFace(p, i0, i3, i1),
                                 MakeFace(p, i1, i3, i2), MakeFace(p, i2, i3, i0)};
  int64_t alive = 4;
  std::vector<char> on_hull(n, 0);
  for (int i : {i0, i1, i2, i3}) on_hull[i] = 1;
  auto edge_key = [](int a, int b) { return (static_cast<uint64_t>(a) << 32) | static_cast<uint32_t>(b); };
  // Directed edge (a → b) → the live face that owns it; the twin (b → a) is its neighbour.
  std::unordered_map<uint64_t, int> edge_face;
  auto link = [&](int f) {
    const HullFace& h = faces[f];
    edge_face[edge_key(h.a, h.b)] = f;
    edge_face[edge_key(h.b, h.c)] = f;
    edge_face[edge_key(h.c, h.a)] = f;
  };
  for (int f = 0; f < 4; ++f) link(f);
  // Insert the extreme points of 26 directions first; their hull then pre-filters the rest
  // (a point inside it can never be on the final hull), which skips most plant vertices.
  std::vector<int> order;
  for (int dx = -1; dx <= 1; ++dx) {
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dz = -1; dz <= 1; ++dz) {
        if (!dx && !dy && !dz) continue;
        const Eigen::Vector3d d(dx, dy, dz);
        int arg = 0;
        for (int i = 1; i < n; ++i) {
          if (d.dot(p[i]) > d.dot(p[arg])) arg = i;
        }
        order.push_back(arg);
      }
    }
  }
  const size_t num_extremes = order.size();
  for (int i = 0; i < n; ++i) order.push_back(i);
  std::vector<HullFace> filter;
  std::vector<int> visible, stack;
  std::vector<int> visit_mark;
  int stamp = 0;
  for (size_t oi = 0; oi < order.size(); ++oi) {
    const int q = order[oi];
    if (oi == num_extremes) {
      for (const HullFace& f : faces) {
        if (f.alive) filter.push_back(f);
      }
    }
    if (on_hull[q]) continue;
    if (oi >= num_extremes) {
      bool inside = true;
      for (const HullFace& f : filter) {
        if (f.normal.dot(p[q]) - f.offset > -eps) {
          inside = false;
          break;
        }
      }
      if (inside) continue;
    }
    // The face that sees q the most; then grow the visible region through neighbours, so it is
    // always connected (near-coplanar points cannot tear the hull).
    int seed = -1;
    double best_distance = eps;
    for (int f = 0; f < static_cast<int>(faces.size()); ++f) {
      if (!faces[f].alive) continue;
      const double d = faces[f].normal.dot(p[q]) - faces[f].offset;
      if (d > best_distance) best_distance = d, seed = f;
    }
    if (seed < 0) continue;
    ++stamp;
    visit_mark.resize(faces.size(), 0);
    visible.clear();
    stack.assign(1, seed);
    visit_mark[seed] = stamp;
    while (!stack.empty()) {
      const int f = stack.back();
      stack.pop_back();
      visible.push_back(f);
      const int v[3] = {faces[f].a, faces[f].b, faces[f].c};
      for (int k = 0; k < 3; ++k) {
        auto it = edge_face.find(edge_key(v[(k + 1) % 3], v[k]));
        if (it == edge_face.end()) continue;
        const int g = it->second;
        if (visit_mark[g] == stamp || !faces[g].alive) continue;
        visit_mark[g] = stamp;
        if (faces[g].normal.dot(p[q]) - faces[g].offset > eps) stack.push_back(g);
      }
    }
    for (int f : visible) faces[f].alive = false;
    std::vector<std::pair<int, int>> horizon;
    for (int f : visible) {
      const int v[3] = {faces[f].a, faces[f].b, faces[f].c};
      for (int k = 0; k < 3; ++k) {
        const int a = v[k], b = v[(k + 1) % 3];
        auto it = edge_face.find(edge_key(b, a));
        if (it != edge_face.end() && faces[it->second].alive) horizon.emplace_back(a, b);
      }
    }
    for (int f : visible) {
      const int v[3] = {faces[f].a, faces[f].b, faces[f].c};
      for (int k = 0; k < 3; ++k) {
        auto it = edge_face.find(edge_key(v[k], v[(k + 1) % 3]));
        if (it != edge_face.end() && it->second == f) edge_face.erase(it);
      }
    }
    alive -= static_cast<int64_t>(visible.size());
    for (const auto& [a, b] : horizon) {
      faces.push_back(MakeFace(p, a, b, q));
      link(static_cast<int>(faces.size()) - 1);
      ++alive;
    }
    on_hull[q] = 1;
    if (static_cast<int64_t>(faces.size()) > 2 * alive + 1024) {  // drop dead faces, relink
      faces.erase(std::remove_if(faces.begin(), faces.end(), [](const HullFace& f) { return !f.alive; }),
                  faces.end());
      edge_face.clear();
      for (int f = 0; f < static_cast<int>(faces.size()); ++f) link(f);
      visit_mark.assign(faces.size(), 0);
    }
  }
  std::vector<int> remap(n, -1);
  for (const HullFace& f : faces) {
    if (!f.alive) continue;
    Eigen::Vector3i tri;
    const int v[3] = {f.a, f.b, f.c};
    for (int k = 0; k < 3; ++k) {
      if (remap[v[k]] < 0) {
        remap[v[k]] = static_cast<int>(hull.vertices.size());
        hull.vertices.push_back(points_in[v[k]]);
      }
      tri[k] = remap[v[k]];
    }
    hull.faces.push_back(tri);
  }
  return hull;
}

}  // namespace plantnerf::mesh
