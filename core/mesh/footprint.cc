#include "core/mesh/footprint.h"

#include <algorithm>

#include "core/util/check.h"

namespace plantnerf::mesh {

double MedianPixelFootprint(const std::vector<Camera>& cameras, const std::vector<Rigid3>& cam_from_world,
                            const Eigen::Vector3d& point, double downscale) {
  THROW_CHECK_EQ(cameras.size(), cam_from_world.size());
  THROW_CHECK_GE(downscale, 1.0);
  std::vector<double> sizes;
  for (size_t i = 0; i < cameras.size(); ++i) {
    const double focal = 0.5 * (cameras[i].fx + cameras[i].fy) / downscale;
    if (!(focal > 0)) continue;
    sizes.push_back((CameraCenterInWorld(cam_from_world[i]) - point).norm() / focal);
  }
  if (sizes.empty()) return 0.0;
  const size_t mid = sizes.size() / 2;
  std::nth_element(sizes.begin(), sizes.begin() + mid, sizes.end());
  if (sizes.size() % 2 == 1) return sizes[mid];
  const double upper = sizes[mid];
  return 0.5 * (upper + *std::max_element(sizes.begin(), sizes.begin() + mid));
}

}  // namespace plantnerf::mesh
