// Rigid and similarity transforms. Name every instance after the frames it maps between:
// `cam_from_world` maps a point in world coordinates to camera coordinates
// (x_in_cam = cam_from_world * x_in_world), `world_from_cam = cam_from_world.Inverse()`.
// Never a bare `pose`.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <optional>
#include <string>
#include <vector>

namespace plantnerf {

using Matrix3x4d = Eigen::Matrix<double, 3, 4>;

// x_b = rotation * x_a + translation for b_from_a.
struct Rigid3 {
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();  // unit quaternion
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Rigid3() = default;
  Rigid3(const Eigen::Quaterniond& rotation, const Eigen::Vector3d& translation)
      : rotation(rotation.normalized()), translation(translation) {}

  // [R | t].
  Matrix3x4d ToMatrix() const;
  // From [R | t]. R is re-orthonormalised (nearest rotation); validate it first with
  // IsRotationMatrix when it comes from user input.
  static Rigid3 FromMatrix(const Matrix3x4d& matrix);
  // From a 4×4 homogeneous matrix (the last row is ignored).
  static Rigid3 FromMatrix4(const Eigen::Matrix4d& matrix);
  // 4×4 homogeneous matrix.
  Eigen::Matrix4d ToMatrix4() const;

  // a_from_b for this = b_from_a.
  Rigid3 Inverse() const;

  // Applies the transform to a point.
  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const {
    return rotation * x + translation;
  }
  // Composition: (c_from_b * b_from_a) = c_from_a.
  Rigid3 operator*(const Rigid3& other) const {
    return Rigid3(rotation * other.rotation, rotation * other.translation + translation);
  }
};

// The camera centre in world coordinates for a cam_from_world transform.
inline Eigen::Vector3d CameraCenterInWorld(const Rigid3& cam_from_world) {
  return cam_from_world.rotation.conjugate() * (-cam_from_world.translation);
}

// The optical axis (+z of the camera) in world coordinates, unit length.
inline Eigen::Vector3d ViewingDirectionInWorld(const Rigid3& cam_from_world) {
  return cam_from_world.rotation.conjugate() * Eigen::Vector3d::UnitZ();
}

// True when `r` is orthonormal (|RᵀR − I|_max < tolerance) with det > 0 and all entries finite.
// On failure writes why to *why (if not null).
bool IsRotationMatrix(const Eigen::Matrix3d& r, double tolerance = 1e-3,
                      std::string* why = nullptr);

// The nearest rotation matrix (SVD), for re-orthonormalising nearly-orthonormal input.
Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& m);

// Angle in radians of the rotation between two rigid transforms (0 = same orientation).
double RotationAngleBetween(const Rigid3& a, const Rigid3& b);

// A similarity: x_b = scale * rotation * x_a + translation.
struct Sim3 {
  double scale = 1.0;
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const {
    return scale * (rotation * x) + translation;
  }
  Sim3 Inverse() const;
  // [sR | t].
  Matrix3x4d ToMatrix() const;
  // Maps a camera pose: for b_from_a = *this and cam_from_a, returns cam_from_b (rigid; the
  // camera centre moves with the similarity, orientation rotates, scale does not apply to R).
  Rigid3 TransformCamFromWorld(const Rigid3& cam_from_a) const;
};

// Least-squares similarity dst_from_src with dst ≈ s R src + t (Umeyama 1991), as used to align
// COLMAP camera centres to ground truth. Needs ≥ 3 non-collinear pairs of equal-length lists;
// returns nullopt otherwise (or when the points are degenerate).
std::optional<Sim3> EstimateSim3Umeyama(const std::vector<Eigen::Vector3d>& src,
                                        const std::vector<Eigen::Vector3d>& dst);

}  // namespace plantnerf
