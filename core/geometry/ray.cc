#include "core/geometry/ray.h"

#include <mutex>

#include "core/util/check.h"

namespace plantnerf {

Eigen::Vector3d PixelDirectionInCam(const Camera& camera, double u, double v) {
  return camera.Unproject(Eigen::Vector2d(u, v)).normalized();
}

Ray PixelRay(const Camera& camera, const Rigid3& cam_from_world, double u, double v) {
  const Eigen::Quaterniond world_from_cam_rotation = cam_from_world.rotation.conjugate();
  Ray ray;
  ray.origin = CameraCenterInWorld(cam_from_world).cast<float>();
  ray.direction =
      (world_from_cam_rotation * PixelDirectionInCam(camera, u, v)).normalized().cast<float>();
  return ray;
}

std::vector<Ray> GenerateRays(const Camera& camera, const Rigid3& cam_from_world, int stride) {
  THROW_CHECK_GT(stride, 0);
  THROW_CHECK(camera.width > 0 && camera.height > 0);
  const Eigen::Matrix3d world_from_cam_r = cam_from_world.rotation.conjugate().toRotationMatrix();
  const Eigen::Vector3f origin = CameraCenterInWorld(cam_from_world).cast<float>();
  std::vector<Ray> rays;
  rays.reserve(static_cast<size_t>((camera.height + stride - 1) / stride) *
               ((camera.width + stride - 1) / stride));
  for (int j = 0; j < camera.height; j += stride) {
    for (int i = 0; i < camera.width; i += stride) {
      Ray ray;
      ray.origin = origin;
      ray.direction =
          (world_from_cam_r * PixelDirectionInCam(camera, i + 0.5, j + 0.5)).normalized().cast<float>();
      rays.push_back(ray);
    }
  }
  return rays;
}

PixelDirectionTable::PixelDirectionTable(const Camera& camera) : camera_(camera) {
  THROW_CHECK(camera.width > 0 && camera.height > 0);
  directions_.resize(static_cast<size_t>(camera.width) * camera.height);
  for (int j = 0; j < camera.height; ++j) {
    for (int i = 0; i < camera.width; ++i) {
      directions_[static_cast<size_t>(j) * camera.width + i] =
          PixelDirectionInCam(camera, i + 0.5, j + 0.5).cast<float>();
    }
  }
}

Ray PixelDirectionTable::WorldRay(const Rigid3& world_from_cam, int col, int row) const {
  Ray ray;
  ray.origin = world_from_cam.translation.cast<float>();
  ray.direction = (world_from_cam.rotation.cast<float>() * at(col, row)).normalized();
  return ray;
}

std::shared_ptr<const PixelDirectionTable> CachedPixelDirections(const Camera& camera) {
  static std::mutex mutex;
  static std::vector<std::weak_ptr<const PixelDirectionTable>> cache;
  std::lock_guard<std::mutex> lock(mutex);
  for (auto it = cache.begin(); it != cache.end();) {
    auto table = it->lock();
    if (!table) {
      it = cache.erase(it);
      continue;
    }
    if (table->camera() == camera) return table;
    ++it;
  }
  auto table = std::make_shared<const PixelDirectionTable>(camera);
  cache.push_back(table);
  return table;
}

}  // namespace plantnerf
