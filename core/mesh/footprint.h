// The mesh voxel from the cameras: the size of one training pixel at the plant.
//
// A training pixel of camera i covers d_i / f_i world units at distance d_i, f_i being its focal
// length in pixels at the resolution the model was trained at (native / downscale): finer
// detail than that is not in the training rays, coarser loses what the field holds (a stem 3
// training pixels wide spans 3 voxels). The rule takes the median over the cameras of
// d_i / f_i with d_i the distance from the camera centre to the plant-box centre.
#pragma once

#include <Eigen/Core>

#include <vector>

#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"

namespace plantnerf::mesh {

// Median over the cameras of ‖centre_i − point‖ / (mean(fx, fy) / downscale), in world units;
// cameras behind which `point` lies count too (the distance is what matters). 0 when there are no
// cameras. `cameras` and `cam_from_world` are parallel; downscale ≥ 1.
double MedianPixelFootprint(const std::vector<Camera>& cameras,
                            const std::vector<Rigid3>& cam_from_world,
                            const Eigen::Vector3d& point_in_world, double downscale = 1.0);

}  // namespace plantnerf::mesh
