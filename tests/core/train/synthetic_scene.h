// A tiny analytic scene for trainer tests: a few coloured spheres (with a shading gradient so
// there is texture) seen from cameras on a ring, rendered by exact ray casting.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <numbers>
#include <vector>

#include "core/geometry/aabb.h"
#include "core/geometry/camera.h"
#include "core/geometry/ray.h"
#include "core/geometry/rigid3.h"
#include "core/model/training_data.h"

namespace plantnerf::train::scene {

struct Sphere {
  Eigen::Vector3d center;
  double radius;
  Eigen::Vector3d color;
};

inline std::vector<Sphere> DefaultSpheres() {
  return {{{0.0, 0.0, 0.0}, 0.45, {0.9, 0.2, 0.1}},
          {{0.55, 0.2, 0.1}, 0.25, {0.1, 0.8, 0.2}},
          {{-0.4, -0.45, 0.2}, 0.3, {0.2, 0.3, 0.95}}};
}

// cam_from_world of a camera at `center` looking at `target` (OpenCV axes, world z up).
inline Rigid3 LookAt(const Eigen::Vector3d& center, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - center).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r.row(0) = x;
  r.row(1) = y;
  r.row(2) = z;
  return Rigid3(Eigen::Quaterniond(r), -r * center);
}

// Colour of the first sphere hit (shaded by the normal's z), or the background.
inline Eigen::Vector3d CastRay(const std::vector<Sphere>& spheres, const Ray& ray,
                               const Eigen::Vector3d& background) {
  double best_t = 1e30;
  Eigen::Vector3d color = background;
  const Eigen::Vector3d o = ray.origin.cast<double>(), d = ray.direction.cast<double>();
  for (const Sphere& s : spheres) {
    const Eigen::Vector3d oc = o - s.center;
    const double b = oc.dot(d), c = oc.squaredNorm() - s.radius * s.radius;
    const double disc = b * b - c;
    if (disc < 0) continue;
    const double t = -b - std::sqrt(disc);
    if (t > 0 && t < best_t) {
      best_t = t;
      const Eigen::Vector3d n = (o + t * d - s.center) / s.radius;
      color = s.color * (0.65 + 0.35 * n.z());
    }
  }
  return color;
}

// `num_views` cameras on a ring of radius 3 (alternating elevation), `size`×`size` pixels.
// `black` renders everything black. Bounds: [-1, 1]^3.
inline std::vector<model::ViewInput> MakeSphereViews(int num_views, int size, bool black = false) {
  const auto spheres = DefaultSpheres();
  std::vector<model::ViewInput> views;
  for (int v = 0; v < num_views; ++v) {
    const double angle = 2.0 * std::numbers::pi * v / num_views;
    const double height = (v % 2 == 0) ? 0.8 : -0.4;
    const Eigen::Vector3d center(3.0 * std::cos(angle), 3.0 * std::sin(angle), height);
    model::ViewInput in;
    in.name = "view" + std::to_string(v);
    in.camera = Camera::Pinhole(size, size, 1.1 * size, 1.1 * size, 0.5 * size, 0.5 * size);
    in.cam_from_world = LookAt(center, Eigen::Vector3d::Zero());
    in.image = Image(size, size, 3);
    for (int row = 0; row < size; ++row) {
      for (int col = 0; col < size; ++col) {
        const Ray ray = PixelRay(in.camera, in.cam_from_world, col + 0.5, row + 0.5);
        const Eigen::Vector3d c = black ? Eigen::Vector3d::Zero()
                                        : CastRay(spheres, ray, Eigen::Vector3d::Zero());
        for (int k = 0; k < 3; ++k) in.image.at(col, row, k) = static_cast<float>(c[k]);
      }
    }
    views.push_back(std::move(in));
  }
  return views;
}

inline AlignedBox SphereBounds() { return AlignedBox(Eigen::Vector3d::Constant(-1), Eigen::Vector3d::Constant(1)); }

}  // namespace plantnerf::train::scene
