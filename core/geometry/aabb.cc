#include "core/geometry/aabb.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace plantnerf {

bool IntersectRayAabb(const Ray& ray, const AlignedBox& box, float* t_near, float* t_far) {
  if (box.IsEmpty()) return false;
  float t0 = 0.0f;
  float t1 = std::numeric_limits<float>::infinity();
  for (int a = 0; a < 3; ++a) {
    const float o = ray.origin[a], d = ray.direction[a];
    const float lo = static_cast<float>(box.min[a]), hi = static_cast<float>(box.max[a]);
    if (d == 0.0f) {
      if (o < lo || o > hi) return false;
      continue;
    }
    const float inv = 1.0f / d;
    float ta = (lo - o) * inv, tb = (hi - o) * inv;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  if (!std::isfinite(t1)) return false;  // only possible with a non-finite ray
  if (t_near) *t_near = t0;
  if (t_far) *t_far = t1;
  return true;
}

double DistancePointToLine(const Eigen::Vector3d& p, const Eigen::Vector3d& origin,
                           const Eigen::Vector3d& direction) {
  const Eigen::Vector3d d = direction.normalized();
  const Eigen::Vector3d v = p - origin;
  return (v - v.dot(d) * d).norm();
}

std::optional<RayBundleFit> ClosestPointToLines(const std::vector<Eigen::Vector3d>& origins,
                                                const std::vector<Eigen::Vector3d>& directions) {
  if (origins.size() != directions.size() || origins.size() < 2) return std::nullopt;
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < origins.size(); ++i) {
    if (!origins[i].allFinite() || !directions[i].allFinite() || directions[i].norm() == 0) {
      return std::nullopt;
    }
    const Eigen::Vector3d d = directions[i].normalized();
    const Eigen::Matrix3d p = Eigen::Matrix3d::Identity() - d * d.transpose();
    a += p;
    b += p * origins[i];
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(a);
  const Eigen::Vector3d ev = eig.eigenvalues();  // ascending
  if (!(ev(2) > 0) || ev(0) < 1e-9 * ev(2)) return std::nullopt;
  RayBundleFit fit;
  fit.point = a.ldlt().solve(b);
  if (!fit.point.allFinite()) return std::nullopt;
  double sum_sq = 0;
  for (size_t i = 0; i < origins.size(); ++i) {
    const double dist = DistancePointToLine(fit.point, origins[i], directions[i]);
    fit.distances.push_back(dist);
    sum_sq += dist * dist;
    fit.max_distance = std::max(fit.max_distance, dist);
  }
  fit.rms_distance = std::sqrt(sum_sq / origins.size());
  return fit;
}

std::optional<RayBundleFit> ClosestPointToRays(const std::vector<Ray>& rays) {
  std::vector<Eigen::Vector3d> origins, directions;
  for (const Ray& r : rays) {
    origins.push_back(r.origin.cast<double>());
    directions.push_back(r.direction.cast<double>());
  }
  return ClosestPointToLines(origins, directions);
}

}  // namespace plantnerf
