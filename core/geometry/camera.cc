#include "core/geometry/camera.h"

#include <fmt/format.h>

#include <Eigen/LU>

#include <algorithm>
#include <cmath>

namespace plantnerf {

std::string_view CameraModelName(CameraModel model) {
  switch (model) {
    case CameraModel::kPinhole:
      return "PINHOLE";
    case CameraModel::kOpenCV:
      return "OPENCV";
  }
  return "UNKNOWN";
}

std::optional<CameraModel> CameraModelFromName(std::string_view name) {
  if (name == "PINHOLE") return CameraModel::kPinhole;
  if (name == "OPENCV") return CameraModel::kOpenCV;
  return std::nullopt;
}

int ScaledSize(int size, double factor) {
  return std::max(1, static_cast<int>(std::lround(size * factor)));
}

Camera Camera::Pinhole(int width, int height, double fx, double fy, double cx, double cy) {
  Camera c;
  c.model = CameraModel::kPinhole;
  c.width = width;
  c.height = height;
  c.fx = fx;
  c.fy = fy;
  c.cx = cx;
  c.cy = cy;
  return c;
}

Camera Camera::OpenCV(int width, int height, double fx, double fy, double cx, double cy,
                      double k1, double k2, double p1, double p2) {
  Camera c = Pinhole(width, height, fx, fy, cx, cy);
  c.model = CameraModel::kOpenCV;
  c.k1 = k1;
  c.k2 = k2;
  c.p1 = p1;
  c.p2 = p2;
  return c;
}

bool Camera::HasDistortion() const {
  return model == CameraModel::kOpenCV && (k1 != 0 || k2 != 0 || p1 != 0 || p2 != 0);
}

Eigen::Vector2d Camera::Distort(const Eigen::Vector2d& xy) const {
  if (!HasDistortion()) return xy;
  const double x = xy.x(), y = xy.y();
  const double x2 = x * x, y2 = y * y, xy_ = x * y, r2 = x2 + y2;
  const double radial = k1 * r2 + k2 * r2 * r2;
  return {x + x * radial + 2 * p1 * xy_ + p2 * (r2 + 2 * x2),
          y + y * radial + p1 * (r2 + 2 * y2) + 2 * p2 * xy_};
}

namespace {
constexpr double kUndistortTolerance = 1e-10;
constexpr int kUndistortMaxIterations = 100;
}  // namespace

Eigen::Vector2d Camera::Undistort(const Eigen::Vector2d& xy_distorted) const {
  if (!HasDistortion()) return xy_distorted;
  Eigen::Vector2d xy = xy_distorted;  // initial guess
  Eigen::Vector2d best = xy;
  double best_err = (Distort(xy) - xy_distorted).norm();
  for (int it = 0; it < kUndistortMaxIterations; ++it) {
    const double x = xy.x(), y = xy.y();
    const double x2 = x * x, y2 = y * y, r2 = x2 + y2;
    const double radial = k1 * r2 + k2 * r2 * r2;
    const double dradial = 2 * (k1 + 2 * k2 * r2);  // d radial / dx = x * dradial
    Eigen::Matrix2d J;
    J(0, 0) = 1 + radial + x * x * dradial + 2 * p1 * y + 6 * p2 * x;
    J(0, 1) = x * y * dradial + 2 * p1 * x + 2 * p2 * y;
    J(1, 0) = x * y * dradial + 2 * p2 * y + 2 * p1 * x;
    J(1, 1) = 1 + radial + y * y * dradial + 2 * p2 * x + 6 * p1 * y;
    const Eigen::Vector2d residual = Distort(xy) - xy_distorted;
    const double det = J.determinant();
    if (!std::isfinite(det) || std::abs(det) < 1e-300) break;
    xy -= J.inverse() * residual;
    const double err = (Distort(xy) - xy_distorted).norm();
    if (!std::isfinite(err)) break;
    if (err < best_err) {
      best_err = err;
      best = xy;
    }
    if (err < kUndistortTolerance * 1e-3) break;
  }
  return best;
}

bool Camera::UndistortConverges(const Eigen::Vector2d& xy_distorted) const {
  return (Distort(Undistort(xy_distorted)) - xy_distorted).norm() < kUndistortTolerance;
}

Eigen::Vector2d Camera::NormalizedToPixel(const Eigen::Vector2d& xy) const {
  return {fx * xy.x() + cx, fy * xy.y() + cy};
}

Eigen::Vector2d Camera::PixelToNormalized(const Eigen::Vector2d& pixel) const {
  return {(pixel.x() - cx) / fx, (pixel.y() - cy) / fy};
}

Eigen::Vector2d Camera::Project(const Eigen::Vector3d& x_in_cam) const {
  const Eigen::Vector2d xy(x_in_cam.x() / x_in_cam.z(), x_in_cam.y() / x_in_cam.z());
  return NormalizedToPixel(Distort(xy));
}

Eigen::Vector3d Camera::Unproject(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d xy = Undistort(PixelToNormalized(pixel));
  return {xy.x(), xy.y(), 1.0};
}

Camera Camera::Scaled(double factor) const {
  Camera c = *this;
  c.width = ScaledSize(width, factor);
  c.height = ScaledSize(height, factor);
  const double sx = width > 0 ? static_cast<double>(c.width) / width : factor;
  const double sy = height > 0 ? static_cast<double>(c.height) / height : factor;
  c.fx = fx * sx;
  c.cx = cx * sx;
  c.fy = fy * sy;
  c.cy = cy * sy;
  return c;
}

bool Camera::IsValid(std::string* error) const {
  auto fail = [&](std::string msg) {
    if (error) *error = std::move(msg);
    return false;
  };
  if (width <= 0 || height <= 0) {
    return fail(fmt::format("image size must be positive (got {}x{})", width, height));
  }
  if (!std::isfinite(fx) || !std::isfinite(fy) || fx <= 0 || fy <= 0) {
    return fail(fmt::format("focal length must be finite and > 0 (got fx={}, fy={})", fx, fy));
  }
  if (!std::isfinite(cx) || !std::isfinite(cy)) {
    return fail(fmt::format("principal point must be finite (got cx={}, cy={})", cx, cy));
  }
  if (!std::isfinite(k1) || !std::isfinite(k2) || !std::isfinite(p1) || !std::isfinite(p2)) {
    return fail(fmt::format("distortion must be finite (got k1={}, k2={}, p1={}, p2={})", k1, k2,
                            p1, p2));
  }
  if (model == CameraModel::kPinhole && (k1 != 0 || k2 != 0 || p1 != 0 || p2 != 0)) {
    return fail("a PINHOLE camera has non-zero distortion coefficients");
  }
  return true;
}

Eigen::Matrix3d Camera::K() const {
  Eigen::Matrix3d k = Eigen::Matrix3d::Identity();
  k(0, 0) = fx;
  k(1, 1) = fy;
  k(0, 2) = cx;
  k(1, 2) = cy;
  return k;
}

double Camera::FieldOfViewX() const { return 2.0 * std::atan(width / (2.0 * fx)); }

}  // namespace plantnerf
