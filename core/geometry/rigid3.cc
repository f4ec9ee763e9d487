#include "core/geometry/rigid3.h"

#include <fmt/format.h>

#include <Eigen/SVD>
#include <cmath>

namespace plantnerf {

Matrix3x4d Rigid3::ToMatrix() const {
  Matrix3x4d m;
  m.leftCols<3>() = rotation.toRotationMatrix();
  m.col(3) = translation;
  return m;
}

Rigid3 Rigid3::FromMatrix(const Matrix3x4d& matrix) {
  const Eigen::Matrix3d r = NearestRotation(matrix.leftCols<3>());
  return Rigid3(Eigen::Quaterniond(r), matrix.col(3));
}

Rigid3 Rigid3::FromMatrix4(const Eigen::Matrix4d& matrix) {
  return FromMatrix(matrix.topRows<3>());
}

Eigen::Matrix4d Rigid3::ToMatrix4() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topRows<3>() = ToMatrix();
  return m;
}

Rigid3 Rigid3::Inverse() const {
  const Eigen::Quaterniond inv = rotation.conjugate();
  return Rigid3(inv, inv * (-translation));
}

bool IsRotationMatrix(const Eigen::Matrix3d& r, double tolerance, std::string* why) {
  if (!r.allFinite()) {
    if (why) *why = "rotation contains NaN or Inf";
    return false;
  }
  const double err = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (err >= tolerance) {
    if (why) *why = fmt::format("rotation is not orthonormal (max |RᵀR − I| = {:.3g})", err);
    return false;
  }
  const double det = r.determinant();
  if (det <= 0) {
    if (why) *why = fmt::format("rotation has determinant {:.3g} (a reflection)", det);
    return false;
  }
  return true;
}

Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& m) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) d(2, 2) = -1;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

double RotationAngleBetween(const Rigid3& a, const Rigid3& b) {
  return a.rotation.angularDistance(b.rotation);
}

Sim3 Sim3::Inverse() const {
  Sim3 inv;
  inv.scale = 1.0 / scale;
  inv.rotation = rotation.conjugate();
  inv.translation = -(inv.scale * (inv.rotation * translation));
  return inv;
}

Matrix3x4d Sim3::ToMatrix() const {
  Matrix3x4d m;
  m.leftCols<3>() = scale * rotation.toRotationMatrix();
  m.col(3) = translation;
  return m;
}

Rigid3 Sim3::TransformCamFromWorld(const Rigid3& cam_from_a) const {
  // world_from_cam in b: centre c_b = s R c_a + t, orientation R_b_from_cam = R * R_a_from_cam.
  const Rigid3 a_from_cam = cam_from_a.Inverse();
  const Rigid3 b_from_cam(rotation * a_from_cam.rotation, (*this) * a_from_cam.translation);
  return b_from_cam.Inverse();
}

std::optional<Sim3> EstimateSim3Umeyama(const std::vector<Eigen::Vector3d>& src,
                                        const std::vector<Eigen::Vector3d>& dst) {
  if (src.size() != dst.size() || src.size() < 3) return std::nullopt;
  const int n = static_cast<int>(src.size());
  Eigen::Matrix3Xd a(3, n), b(3, n);
  for (int i = 0; i < n; ++i) {
    if (!src[i].allFinite() || !dst[i].allFinite()) return std::nullopt;
    a.col(i) = src[i];
    b.col(i) = dst[i];
  }
  // Degenerate input: the centred source must span at least a line-free plane (rank ≥ 2).
  const Eigen::Matrix3Xd ac = a.colwise() - a.rowwise().mean();
  Eigen::JacobiSVD<Eigen::Matrix3Xd> svd(ac);
  const Eigen::Vector3d sv = svd.singularValues();
  if (sv(0) <= 0 || sv(1) <= 1e-9 * sv(0)) return std::nullopt;
  const Eigen::Matrix4d t = Eigen::umeyama(a, b, /*with_scaling=*/true);
  if (!t.allFinite()) return std::nullopt;
  const Eigen::Matrix3d sr = t.topLeftCorner<3, 3>();
  const double scale = std::cbrt(sr.determinant());
  if (!(scale > 0)) return std::nullopt;
  Sim3 sim;
  sim.scale = scale;
  sim.rotation = Eigen::Quaterniond(NearestRotation(sr / scale));
  sim.translation = t.topRightCorner<3, 1>();
  return sim;
}

}  // namespace plantnerf
