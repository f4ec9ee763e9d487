#include "core/geometry/circle_fit.h"

#include <Eigen/Dense>
#include <cmath>

namespace plantnerf {

std::optional<Circle3> FitCircle3d(const std::vector<Eigen::Vector3d>& points) {
  const int n = static_cast<int>(points.size());
  if (n < 3) return std::nullopt;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) {
    if (!p.allFinite()) return std::nullopt;
    mean += p;
  }
  mean /= n;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : points) cov += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  const Eigen::Vector3d ev = eig.eigenvalues();  // ascending
  if (!(ev(2) > 0) || ev(1) < 1e-12 * ev(2)) return std::nullopt;  // collinear
  const Eigen::Vector3d normal = eig.eigenvectors().col(0);
  const Eigen::Vector3d e1 = eig.eigenvectors().col(2), e2 = normal.cross(e1);
  std::vector<Eigen::Vector2d> q(n);
  for (int i = 0; i < n; ++i) q[i] = {(points[i] - mean).dot(e1), (points[i] - mean).dot(e2)};
  // Kåsa: x² + y² + D x + E y + F = 0.
  Eigen::MatrixXd a(n, 3);
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) {
    a.row(i) << q[i].x(), q[i].y(), 1.0;
    b(i) = -(q[i].squaredNorm());
  }
  const Eigen::Vector3d s = a.colPivHouseholderQr().solve(b);
  Eigen::Vector2d c(-0.5 * s(0), -0.5 * s(1));
  double r2 = c.squaredNorm() - s(2);
  if (!(r2 > 0)) return std::nullopt;
  double r = std::sqrt(r2);
  // Gauss-Newton on the geometric residuals |q − c| − r.
  for (int it = 0; it < 20; ++it) {
    Eigen::MatrixXd j(n, 3);
    Eigen::VectorXd res(n);
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector2d d = q[i] - c;
      const double len = d.norm();
      if (len == 0) return std::nullopt;
      res(i) = len - r;
      j.row(i) << -d.x() / len, -d.y() / len, -1.0;
    }
    const Eigen::Vector3d step = (j.transpose() * j).ldlt().solve(-j.transpose() * res);
    if (!step.allFinite()) break;
    c += step.head<2>();
    r += step(2);
    if (step.norm() < 1e-12 * (1 + r)) break;
  }
  Circle3 circle;
  circle.center = mean + c.x() * e1 + c.y() * e2;
  circle.normal = normal;
  circle.radius = r;
  double sr = 0, sp = 0;
  for (int i = 0; i < n; ++i) {
    const double radial = (q[i] - c).norm() - r;
    const double plane = (points[i] - mean).dot(normal);
    sr += radial * radial;
    sp += plane * plane;
  }
  circle.rms_radial_residual = std::sqrt(sr / n);
  circle.rms_plane_residual = std::sqrt(sp / n);
  return circle;
}

}  // namespace plantnerf
