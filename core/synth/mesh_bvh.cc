#include "core/synth/mesh_bvh.h"

#include <algorithm>
#include <cmath>

namespace plantnerf::synth {

MeshBvh::MeshBvh(const TriangleMesh& mesh) : mesh_(mesh) {
  const int n = static_cast<int>(mesh.faces.size());
  order_.resize(n);
  std::vector<Eigen::Vector3f> centroids(n);
  for (int f = 0; f < n; ++f) {
    order_[f] = f;
    const auto& t = mesh.faces[f];
    centroids[f] = (mesh.vertices[t[0]] + mesh.vertices[t[1]] + mesh.vertices[t[2]]) / 3.0f;
  }
  nodes_.reserve(n > 0 ? 2 * (n / 2 + 1) : 1);
  if (n > 0) BuildRecursive(0, n, centroids, 0);
}

int MeshBvh::BuildRecursive(int first, int count, std::vector<Eigen::Vector3f>& centroids, int depth) {
  const int index = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  Eigen::AlignedBox3f box, cbox;
  for (int i = first; i < first + count; ++i) {
    const auto& t = mesh_.faces[order_[i]];
    for (int k = 0; k < 3; ++k) box.extend(mesh_.vertices[t[k]]);
    cbox.extend(centroids[order_[i]]);
  }
  nodes_[index].box_min = box.min();
  nodes_[index].box_max = box.max();
  if (count <= 4 || depth > 60) {
    nodes_[index].first = first;
    nodes_[index].count = count;
    return index;
  }
  int axis = 0;
  cbox.sizes().maxCoeff(&axis);
  const int mid = first + count / 2;
  std::nth_element(order_.begin() + first, order_.begin() + mid, order_.begin() + first + count,
                   [&](int a, int b) {
                     if (centroids[a][axis] != centroids[b][axis]) return centroids[a][axis] < centroids[b][axis];
                     return a < b;
                   });
  // Children are allocated consecutively: left at index + 1 … ; we store the left index and
  // find the right one by recursion order, so record both explicitly.
  const int left = BuildRecursive(first, mid - first, centroids, depth + 1);
  const int right = BuildRecursive(mid, first + count - mid, centroids, depth + 1);
  nodes_[index].left = left;
  nodes_[index].first = right;  // interior nodes keep the right child's index in `first`
  nodes_[index].count = 0;
  return index;
}

namespace {

inline bool SlabHit(const Eigen::Vector3f& origin, const Eigen::Vector3f& inv_dir,
                    const Eigen::Vector3f& bmin, const Eigen::Vector3f& bmax, float t_min,
                    float t_max, float* t_entry) {
  float t0 = t_min, t1 = t_max;
  for (int a = 0; a < 3; ++a) {
    float ta = (bmin[a] - origin[a]) * inv_dir[a];
    float tb = (bmax[a] - origin[a]) * inv_dir[a];
    if (ta > tb) std::swap(ta, tb);
    // NaN (0 * inf) compares false and leaves the interval unchanged.
    if (ta > t0) t0 = ta;
    if (tb < t1) t1 = tb;
    if (t0 > t1) return false;
  }
  *t_entry = t0;
  return true;
}

// Möller–Trumbore in double for robust thin-leaf hits. Two-sided.
inline bool TriangleHit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3f& a,
                        const Eigen::Vector3f& b, const Eigen::Vector3f& c, double* t, double* u,
                        double* v) {
  const Eigen::Vector3d a_d = a.cast<double>();
  const Eigen::Vector3d e1 = b.cast<double>() - a_d, e2 = c.cast<double>() - a_d;
  const Eigen::Vector3d p = d.cross(e2);
  const double det = e1.dot(p);
  if (std::abs(det) < 1e-20) return false;
  const double inv = 1.0 / det;
  const Eigen::Vector3d s = o - a_d;
  *u = s.dot(p) * inv;
  if (*u < 0.0 || *u > 1.0) return false;
  const Eigen::Vector3d q = s.cross(e1);
  *v = d.dot(q) * inv;
  if (*v < 0.0 || *u + *v > 1.0) return false;
  *t = e2.dot(q) * inv;
  return true;
}

}  // namespace

template <bool kAnyHit>
RayHit MeshBvh::Traverse(const Ray& ray, float t_min, float t_max) const {
  RayHit best;
  if (nodes_.empty()) return best;
  const Eigen::Vector3f inv_dir = ray.direction.cwiseInverse();
  const Eigen::Vector3d o = ray.origin.cast<double>(), d = ray.direction.cast<double>();
  double best_t = t_max;
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    float entry;
    if (!SlabHit(ray.origin, inv_dir, node.box_min, node.box_max, t_min, static_cast<float>(best_t) * 1.0001f + 1e-6f, &entry)) continue;
    if (node.left < 0) {
      for (int i = node.first; i < node.first + node.count; ++i) {
        const int f = order_[i];
        const auto& tri = mesh_.faces[f];
        double t, u, v;
        if (TriangleHit(o, d, mesh_.vertices[tri[0]], mesh_.vertices[tri[1]], mesh_.vertices[tri[2]], &t, &u, &v) &&
            t > t_min && t < best_t) {
          best_t = t;
          best.hit = true;
          best.t = static_cast<float>(t);
          best.face = f;
          best.u = static_cast<float>(u);
          best.v = static_cast<float>(v);
          if (kAnyHit) return best;
        }
      }
    } else if (top + 2 <= 128) {
      stack[top++] = node.first;  // right child
      stack[top++] = node.left;
    }
  }
  return best;
}

RayHit MeshBvh::Intersect(const Ray& ray, float t_min, float t_max) const {
  return Traverse<false>(ray, t_min, t_max);
}

bool MeshBvh::Occluded(const Ray& ray, float t_min, float t_max) const {
  return Traverse<true>(ray, t_min, t_max).hit;
}

}  // namespace plantnerf::synth
