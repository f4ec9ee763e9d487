// Axis-aligned boxes, ray/box intersection, and the point nearest to a bundle of rays (the
// cameras' common look-at region, used for scene bounds when there are no SfM points).
#pragma once

#include <Eigen/Core>

#include <limits>
#include <optional>
#include <vector>

#include "core/geometry/ray.h"

namespace plantnerf {

// [min, max] per axis. Empty when any min > max (the default-constructed box is empty).
struct AlignedBox {
  Eigen::Vector3d min = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d max = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());

  AlignedBox() = default;
  AlignedBox(const Eigen::Vector3d& min, const Eigen::Vector3d& max) : min(min), max(max) {}

  bool IsEmpty() const { return (min.array() > max.array()).any(); }
  // Grows the box to contain `p`.
  void Extend(const Eigen::Vector3d& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
  void Extend(const AlignedBox& other) {
    min = min.cwiseMin(other.min);
    max = max.cwiseMax(other.max);
  }
  Eigen::Vector3d Center() const { return 0.5 * (min + max); }
  Eigen::Vector3d Size() const { return max - min; }
  bool Contains(const Eigen::Vector3d& p) const {
    return (p.array() >= min.array()).all() && (p.array() <= max.array()).all();
  }
  // The box scaled by `factor` about its centre.
  AlignedBox Scaled(double factor) const {
    const Eigen::Vector3d c = Center(), h = 0.5 * factor * Size();
    return {c - h, c + h};
  }
  // The box grown by `margin` on every side.
  AlignedBox Expanded(double margin) const {
    return {min.array() - margin, max.array() + margin};
  }
  bool operator==(const AlignedBox& other) const = default;
};

// Slab test of the ray (t ≥ 0) against the box. On a hit, returns true with
// *t_near = max(entry, 0) (0 when the origin is inside) and *t_far = exit, t_near ≤ t_far.
// Handles direction components that are exactly zero. Empty boxes never hit.
bool IntersectRayAabb(const Ray& ray, const AlignedBox& box, float* t_near, float* t_far);

// Distance from point `p` to the infinite line origin + t·direction (direction need not be unit).
double DistancePointToLine(const Eigen::Vector3d& p, const Eigen::Vector3d& origin,
                           const Eigen::Vector3d& direction);

// The least-squares point nearest to a set of lines (origin_i + t·direction_i):
// argmin_p Σ |(I − d dᵀ)(p − o)|². With all cameras' optical axes this is the common look-at point.
struct RayBundleFit {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  std::vector<double> distances;  // distance of each line to `point`
  double rms_distance = 0;        // sqrt(mean(distances²))
  double max_distance = 0;
};

// Nullopt when fewer than 2 lines, on non-finite input, or when the lines are (nearly) parallel so
// the point is not determined.
std::optional<RayBundleFit> ClosestPointToLines(const std::vector<Eigen::Vector3d>& origins,
                                                const std::vector<Eigen::Vector3d>& directions);

// As above, for float rays.
std::optional<RayBundleFit> ClosestPointToRays(const std::vector<Ray>& rays);

}  // namespace plantnerf
