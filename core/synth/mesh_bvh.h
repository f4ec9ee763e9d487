// A bounding-volume hierarchy over a TriangleMesh for exact ray casting: ground-truth depth and
// silhouettes from core/geometry rays (the renderer's tests), and visibility (occluded regions).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <limits>
#include <vector>

#include "core/geometry/ray.h"
#include "core/geometry/triangle_mesh.h"

namespace plantnerf::synth {

// The nearest intersection of a ray with the mesh.
struct RayHit {
  bool hit = false;  // false: the ray misses every triangle
  float t = std::numeric_limits<float>::infinity();  // distance along the (unit) ray direction
  int face = -1;     // index of the triangle hit
  float u = 0, v = 0;  // barycentric coordinates of the hit (weights of vertices 1 and 2)
};

// Binary BVH (median split on the longest centroid axis, 4 triangles per leaf). Holds a
// reference to the mesh's vertices and faces: the mesh must outlive it and stay unchanged.
class MeshBvh {
 public:
  // Builds the hierarchy; O(n log n).
  explicit MeshBvh(const TriangleMesh& mesh);

  // Nearest hit with t in (t_min, t_max). Triangles are two-sided.
  RayHit Intersect(const Ray& ray, float t_min = 0.0f,
                   float t_max = std::numeric_limits<float>::infinity()) const;
  // True when anything is hit with t in (t_min, t_max) (any hit, early out).
  bool Occluded(const Ray& ray, float t_min, float t_max) const;

  // Number of nodes (for tests).
  size_t NumNodes() const { return nodes_.size(); }

 private:
  struct Node {
    Eigen::Vector3f box_min, box_max;
    int left = -1;       // interior: index of the left child (right = left + 1); leaf: -1
    int first = 0, count = 0;  // leaf: range in order_
  };
  int BuildRecursive(int first, int count, std::vector<Eigen::Vector3f>& centroids, int depth);
  template <bool kAnyHit>
  RayHit Traverse(const Ray& ray, float t_min, float t_max) const;

  const TriangleMesh& mesh_;
  std::vector<Node> nodes_;
  std::vector<int> order_;  // face indices, grouped by leaf
};

}  // namespace plantnerf::synth
