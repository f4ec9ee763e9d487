// Fitting a circle to 3D points (camera centres of an orbit capture): the best plane by PCA,
// then an algebraic (Kåsa) circle fit in that plane refined by Gauss-Newton on the geometric
// distance.
#pragma once

#include <Eigen/Core>

#include <optional>
#include <vector>

namespace plantnerf {

struct Circle3 {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit normal of the circle's plane
  double radius = 0;
  double rms_radial_residual = 0;   // rms of (|p − centre|_in-plane − radius)
  double rms_plane_residual = 0;    // rms distance of the points to the plane
};

// Nullopt for fewer than 3 points, non-finite input or collinear points.
std::optional<Circle3> FitCircle3d(const std::vector<Eigen::Vector3d>& points);

}  // namespace plantnerf
