// Camera intrinsics: pinhole and OpenCV (k1 k2 p1 p2) models.
//
// Conventions (also in docs/formats.md):
//  * Camera axes are OpenCV/COLMAP: x right, y down, z forward (the camera looks along +z).
//  * Pixel coordinates are continuous, with the top-left CORNER of the image at (0, 0): the centre
//    of the pixel in column i, row j is (i + 0.5, j + 0.5) (the COLMAP convention). u grows to the
//    right (columns), v grows down (rows). cx, cy are in this convention.
//  * "Normalised" coordinates are (x/z, y/z) of a point in the camera frame, before distortion
//    ("undistorted") or after ("distorted"). pixel = (fx * xd + cx, fy * yd + cy).
//  * OPENCV distortion, as in OpenCV and COLMAP's OPENCV model, with r² = x² + y²:
//      xd = x (1 + k1 r² + k2 r⁴) + 2 p1 x y + p2 (r² + 2 x²)
//      yd = y (1 + k1 r² + k2 r⁴) + p1 (r² + 2 y²) + 2 p2 x y
//    A kPinhole camera has k1 = k2 = p1 = p2 = 0 by definition (the fields are ignored).
#pragma once

#include <Eigen/Core>

#include <optional>
#include <string>
#include <string_view>

namespace plantnerf {

// The camera models we represent exactly. Readers map other models onto these where the mapping
// is exact (COLMAP SIMPLE_PINHOLE/PINHOLE → kPinhole; SIMPLE_RADIAL/RADIAL/OPENCV → kOpenCV).
enum class CameraModel {
  kPinhole,  // fx fy cx cy
  kOpenCV,   // fx fy cx cy k1 k2 p1 p2
};

// "PINHOLE" / "OPENCV" (the COLMAP names).
std::string_view CameraModelName(CameraModel model);
// Inverse of CameraModelName (case-sensitive); nullopt for any other string.
std::optional<CameraModel> CameraModelFromName(std::string_view name);

// Image size after scaling a side of `size` pixels by `factor` (rounded, at least 1). LoadImage
// with a downscale d produces ScaledSize(w, 1.0 / d) × ScaledSize(h, 1.0 / d); Camera::Scaled
// uses the same rule, so a scaled camera always matches a downscaled image.
int ScaledSize(int size, double factor);

// A camera's intrinsics (no pose; see Rigid3 for cam_from_world).
struct Camera {
  CameraModel model = CameraModel::kPinhole;
  int width = 0;   // image width in pixels
  int height = 0;  // image height in pixels
  double fx = 0, fy = 0;  // focal lengths in pixels
  double cx = 0, cy = 0;  // principal point in pixels (corner convention, see above)
  double k1 = 0, k2 = 0;  // radial distortion (kOpenCV only)
  double p1 = 0, p2 = 0;  // tangential distortion (kOpenCV only)

  // A pinhole camera.
  static Camera Pinhole(int width, int height, double fx, double fy, double cx, double cy);
  // An OPENCV camera.
  static Camera OpenCV(int width, int height, double fx, double fy, double cx, double cy,
                       double k1, double k2, double p1, double p2);

  // True when the model is kOpenCV and any distortion coefficient is non-zero.
  bool HasDistortion() const;

  // Applies the distortion to undistorted normalised coordinates (identity for kPinhole).
  Eigen::Vector2d Distort(const Eigen::Vector2d& xy_undistorted) const;
  // Inverts Distort by Newton iteration (analytic Jacobian) to |Distort(result) − xy| < 1e-10.
  // For coordinates outside the region where the distortion is invertible, returns the last
  // iterate (the best found); UndistortConverges tells whether it converged.
  Eigen::Vector2d Undistort(const Eigen::Vector2d& xy_distorted) const;
  // Whether Undistort(xy_distorted) meets the 1e-10 tolerance.
  bool UndistortConverges(const Eigen::Vector2d& xy_distorted) const;

  // Pixel of a point in the camera frame (z > 0 expected), with distortion.
  Eigen::Vector2d Project(const Eigen::Vector3d& x_in_cam) const;
  // Undistorted ray direction in the camera frame through continuous pixel `pixel`, with z = 1
  // (not unit length). Project(Unproject(p)) == p.
  Eigen::Vector3d Unproject(const Eigen::Vector2d& pixel) const;

  // Pixel ↔ distorted normalised coordinates (the linear part only: K and K⁻¹).
  Eigen::Vector2d NormalizedToPixel(const Eigen::Vector2d& xy_distorted) const;
  Eigen::Vector2d PixelToNormalized(const Eigen::Vector2d& pixel) const;

  // The camera for the image resized by `factor` (0.5 = half size; for --downscale d use 1/d).
  // The new size is ScaledSize(width, factor) × ScaledSize(height, factor); fx, cx scale by
  // new_width / width and fy, cy by new_height / height (exact in the corner convention);
  // distortion coefficients are unchanged (they act on normalised coordinates).
  Camera Scaled(double factor) const;

  // Checks sizes > 0, finite positive focal lengths, finite principal point and distortion.
  // On failure writes a human-readable reason to *error (if not null) and returns false.
  bool IsValid(std::string* error = nullptr) const;

  // The 3×3 intrinsic matrix K.
  Eigen::Matrix3d K() const;

  // Horizontal field of view in radians, 2·atan(width / (2 fx)).
  double FieldOfViewX() const;

  bool operator==(const Camera& other) const = default;
};

}  // namespace plantnerf
