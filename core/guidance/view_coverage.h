// Coverage-aware epistemic signal for re-capture guidance (issue 7; a deviation from the paper,
// which ranks directions by MC-Dropout U_ep alone). For each plant pixel of a virtual view:
//   x      = the expected surface point on the pixel's ray (composited depth / opacity),
//   seen_j = training camera j sees x: x projects inside its image, in front of it, and is not
//            behind the surface that camera's own (deterministic) depth map shows at that pixel,
//            within a relative tolerance (a shadow-map test against the trained field's geometry),
//   θ(x)   = the angle at x between the direction to the virtual camera and the direction to the
//            nearest training camera that sees x; 180° when no training camera sees x.
// A view's coverage angle is the mean θ over its plant pixels: the number of degrees the view is
// away from the nearest camera that actually observed what it shows. Unlike MC dropout in the
// small colour head (whose U_ep varies ±25 % between views for reasons unrelated to coverage),
// it knows where the cameras were and what they saw (cf. visibility-based NeRF uncertainty:
// Neural Visibility Field, Xue et al., CVPR 2024; coverage-based view selection, COVER 2026).
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"
#include "core/model/ray_renderer.h"

namespace plantnerf {
class ThreadPool;
}

namespace plantnerf::guidance {

// Options of the coverage term.
struct CoverageOptions {
  int max_cameras = 64;            // training cameras used, evenly subsampled (≥ 1)
  int depth_map_size = 64;         // longer side of the training cameras' depth maps, px (≥ 8)
  float min_opacity = 0.5f;        // a depth-map pixel with less opacity shows no surface, (0, 1]
  double depth_tolerance = 0.03;   // x is seen when ‖x − c‖ ≤ (1 + this) · depth at its pixel, ≥ 0
  // Validates the options; writes what is wrong to `error`.
  bool IsValid(std::string* error) const;
};

// A training camera (intrinsics and pose).
struct CoverageCamera {
  Camera camera;
  Rigid3 cam_from_world;
};

// Appends one ray per pixel centre of `camera` (row-major): origin = the camera centre, unit
// direction in world (distortion removed), as float triples.
void AppendPixelRays(const Camera& camera, const Rigid3& cam_from_world, std::vector<float>* origins,
                     std::vector<float>* directions);

// The training cameras' depth maps and the per-pixel coverage angle of virtual views.
class ViewCoverage {
 public:
  // Renders the depth maps of (at most options.max_cameras of) `cameras` with `model`
  // (no dropout). `cameras` must not be empty; throws UserError for invalid options.
  ViewCoverage(const model::ModelView& model, const std::vector<CoverageCamera>& cameras,
               const CoverageOptions& options, ThreadPool* pool = nullptr);

  // θ(x) in degrees (see the file comment) of the surface point at distance `depth` along the
  // unit ray (origin, direction).
  float AngleDeg(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double depth) const;

  // Training cameras used.
  int NumCameras() const { return static_cast<int>(views_.size()); }

 private:
  struct DepthView {
    Camera camera;                // scaled to the depth map
    Rigid3 cam_from_world;
    Eigen::Vector3d center_in_world;
    std::vector<float> distance;  // per pixel: distance to the surface, +inf where none
  };
  std::vector<DepthView> views_;
  CoverageOptions options_;
};

}  // namespace plantnerf::guidance
