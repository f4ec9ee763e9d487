// Rays through pixels. Rays are in float (the trainer works in float); their construction is done
// in double and rounded once.
#pragma once

#include <Eigen/Core>

#include <memory>
#include <vector>

#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"

namespace plantnerf {

// origin + t * direction, t ≥ 0. `direction` is unit length.
struct Ray {
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();
  Eigen::Vector3f direction = Eigen::Vector3f::UnitZ();

  Eigen::Vector3f At(float t) const { return origin + t * direction; }
};

// The world-space ray through continuous pixel (u, v) (corner convention: the centre of pixel
// (col i, row j) is (i + 0.5, j + 0.5)), with distortion removed. The origin is the camera centre.
Ray PixelRay(const Camera& camera, const Rigid3& cam_from_world, double u, double v);

// Unit direction in the camera frame through continuous pixel (u, v) (undistorted).
Eigen::Vector3d PixelDirectionInCam(const Camera& camera, double u, double v);

// Rays through the centres of pixels (i, j) for i = 0, stride, 2·stride, … < width and likewise
// j < height, row-major (j outer, i inner): ceil(h/stride) · ceil(w/stride) rays.
std::vector<Ray> GenerateRays(const Camera& camera, const Rigid3& cam_from_world, int stride = 1);

// Per-pixel unit directions in the camera frame for every pixel centre of a camera, row-major
// (index = row * width + col). Undistorting is iterative, so the trainer precomputes this once
// per camera and rotates directions into the world per frame:
//   dir_in_world = world_from_cam.rotation * table.at(col, row).
class PixelDirectionTable {
 public:
  explicit PixelDirectionTable(const Camera& camera);

  const Camera& camera() const { return camera_; }
  // Unit direction in the camera frame through the centre of pixel (col, row).
  const Eigen::Vector3f& at(int col, int row) const { return directions_[row * camera_.width + col]; }
  // All directions, row-major.
  const std::vector<Eigen::Vector3f>& directions() const { return directions_; }

  // World-space ray through the centre of pixel (col, row) for a camera at world_from_cam.
  Ray WorldRay(const Rigid3& world_from_cam, int col, int row) const;

 private:
  Camera camera_;
  std::vector<Eigen::Vector3f> directions_;
};

// A process-wide cache of PixelDirectionTables keyed by camera (exact equality of all fields).
// Thread-safe. Tables stay alive while any caller holds them.
std::shared_ptr<const PixelDirectionTable> CachedPixelDirections(const Camera& camera);

}  // namespace plantnerf
