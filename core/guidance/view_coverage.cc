#include "core/guidance/view_coverage.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "core/geometry/ray.h"
#include "core/util/check.h"

namespace plantnerf::guidance {

bool CoverageOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (max_cameras < 1) return fail(fmt::format("coverage max_cameras must be >= 1 (got {})", max_cameras));
  if (depth_map_size < 8 || depth_map_size > 4096) {
    return fail(fmt::format("coverage depth_map_size must be in [8, 4096] (got {})", depth_map_size));
  }
  if (!(min_opacity > 0.0f && min_opacity <= 1.0f)) {
    return fail(fmt::format("coverage min_opacity must be in (0, 1] (got {})", min_opacity));
  }
  if (!(depth_tolerance >= 0.0) || !std::isfinite(depth_tolerance)) {
    return fail(fmt::format("coverage depth_tolerance must be >= 0 (got {})", depth_tolerance));
  }
  return true;
}

void AppendPixelRays(const Camera& camera, const Rigid3& cam_from_world, std::vector<float>* origins,
                     std::vector<float>* directions) {
  for (const Ray& ray : GenerateRays(camera, cam_from_world, 1)) {
    for (int k = 0; k < 3; ++k) {
      origins->push_back(ray.origin[k]);
      directions->push_back(ray.direction[k]);
    }
  }
}

ViewCoverage::ViewCoverage(const model::ModelView& model, const std::vector<CoverageCamera>& cameras,
                           const CoverageOptions& options, ThreadPool* pool)
    : options_(options) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("guidance coverage options", error);
  THROW_CHECK(!cameras.empty());
  const size_t n = cameras.size(), m = std::min<size_t>(n, options.max_cameras);
  std::vector<float> origins, directions;
  for (size_t i = 0; i < m; ++i) {
    const CoverageCamera& c = cameras[i * n / m];  // evenly subsampled
    DepthView v;
    v.camera = c.camera.Scaled(static_cast<double>(options.depth_map_size) /
                               std::max(c.camera.width, c.camera.height));
    v.cam_from_world = c.cam_from_world;
    v.center_in_world = CameraCenterInWorld(c.cam_from_world);
    AppendPixelRays(v.camera, v.cam_from_world, &origins, &directions);
    views_.push_back(std::move(v));
  }
  model::RenderResult r;
  model::RenderRays(model, origins.data(), directions.data(), static_cast<int64_t>(origins.size() / 3),
                    DropoutMode::Off(), &r, pool);
  size_t p = 0;
  for (DepthView& v : views_) {
    v.distance.resize(static_cast<size_t>(v.camera.width) * v.camera.height);
    for (float& d : v.distance) {
      d = r.opacity[p] >= options.min_opacity ? r.depth[p] / r.opacity[p] : std::numeric_limits<float>::infinity();
      ++p;
    }
  }
}

float ViewCoverage::AngleDeg(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                             double depth) const {
  const Eigen::Vector3d x = origin + depth * direction;
  const Eigen::Vector3d to_view = -direction;
  double best_cos = -2.0;
  for (const DepthView& v : views_) {
    const Eigen::Vector3d x_in_cam = v.cam_from_world * x;
    if (x_in_cam.z() <= 0) continue;
    const Eigen::Vector2d px = v.camera.Project(x_in_cam);
    const int col = static_cast<int>(std::floor(px.x())), row = static_cast<int>(std::floor(px.y()));
    if (col < 0 || row < 0 || col >= v.camera.width || row >= v.camera.height) continue;
    const Eigen::Vector3d to_camera = v.center_in_world - x;
    const double distance = to_camera.norm();
    if (distance > (1.0 + options_.depth_tolerance) * v.distance[static_cast<size_t>(row) * v.camera.width + col]) {
      continue;  // occluded: that camera saw a surface in front of x
    }
    best_cos = std::max(best_cos, to_view.dot(to_camera) / distance);
  }
  if (best_cos < -1.5) return 180.0f;
  return static_cast<float>(std::acos(std::clamp(best_cos, -1.0, 1.0)) * 180.0 / M_PI);
}

}  // namespace plantnerf::guidance
