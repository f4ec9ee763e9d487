#include "core/synth/raycast_render.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/geometry/ray.h"
#include "core/util/check.h"
#include "core/util/threads.h"

namespace plantnerf::synth {
namespace {

Eigen::Vector3f SampleBilinear(const RgbTexture& tex, const Eigen::Vector2f& uv) {
  if (tex.width <= 0) return Eigen::Vector3f::Ones();
  const float x = std::clamp(uv.x(), 0.0f, 1.0f) * tex.width - 0.5f;
  const float y = std::clamp(uv.y(), 0.0f, 1.0f) * tex.height - 0.5f;
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const float fx = x - x0, fy = y - y0;
  auto at = [&](int i, int j) -> Eigen::Vector3f {
    i = std::clamp(i, 0, tex.width - 1);
    j = std::clamp(j, 0, tex.height - 1);
    const uint8_t* p = &tex.rgb[(static_cast<size_t>(j) * tex.width + i) * 3];
    return Eigen::Vector3f(p[0], p[1], p[2]) / 255.0f;
  };
  return (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x0 + 1, y0)) +
         fy * ((1 - fx) * at(x0, y0 + 1) + fx * at(x0 + 1, y0 + 1));
}

}  // namespace

bool RaycastOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (!(background.array() >= 0).all() || !(background.array() <= 1).all()) return fail("background must be in [0, 1]");
  if (!(light_dir_world.norm() > 0) || !light_dir_world.allFinite()) return fail("light_dir_world must be a non-zero vector");
  if (!(ambient >= 0 && diffuse >= 0 && backlight >= 0)) return fail("light levels must be >= 0");
  if (samples_per_axis < 1 || samples_per_axis > 8) return fail(fmt::format("samples_per_axis must be in [1, 8] (got {})", samples_per_axis));
  return true;
}

RaycastImage RaycastRender(const SynthPlant& plant, const MeshBvh& bvh, const Camera& camera,
                           const Rigid3& cam_from_world, const RaycastOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("raycast options", error);
  const TriangleMesh& mesh = plant.mesh;
  THROW_CHECK(mesh.IsConsistent());
  RaycastImage image;
  image.width = camera.width;
  image.height = camera.height;
  const size_t n = static_cast<size_t>(camera.width) * camera.height;
  image.rgb.assign(n * 3, 0.0f);
  image.labels.assign(n, 0);
  image.depth.assign(n, 0.0f);
  const Eigen::Vector3f light = options.light_dir_world.normalized();
  const Eigen::Vector3d axis = ViewingDirectionInWorld(cam_from_world);
  const Eigen::Vector3f eye = CameraCenterInWorld(cam_from_world).cast<float>();
  const int s = options.samples_per_axis;

  auto shade = [&](const Ray& ray, RayHit* hit_out) -> Eigen::Vector3f {
    const RayHit hit = bvh.Intersect(ray);
    if (hit_out) *hit_out = hit;
    if (!hit.hit) return options.background;
    const auto& f = mesh.faces[hit.face];
    const float w0 = 1.0f - hit.u - hit.v, w1 = hit.u, w2 = hit.v;
    Eigen::Vector3f normal;
    if (mesh.vertex_normals.empty()) {
      normal = (mesh.vertices[f[1]] - mesh.vertices[f[0]]).cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]);
    } else {
      normal = w0 * mesh.vertex_normals[f[0]] + w1 * mesh.vertex_normals[f[1]] + w2 * mesh.vertex_normals[f[2]];
    }
    normal.normalize();
    const Eigen::Vector3f position = ray.At(hit.t);
    if (normal.dot(eye - position) < 0) normal = -normal;
    const float lambert = std::max(normal.dot(light), 0.0f);
    const float through = std::max(-normal.dot(light), 0.0f) * options.backlight;
    Eigen::Vector3f color = mesh.vertex_colors.empty()
                                ? Eigen::Vector3f::Constant(0.7f)
                                : Eigen::Vector3f(w0 * mesh.vertex_colors[f[0]] + w1 * mesh.vertex_colors[f[1]] +
                                                  w2 * mesh.vertex_colors[f[2]]);
    if (options.use_texture && !mesh.vertex_uvs.empty()) {
      const Eigen::Vector2f uv = w0 * mesh.vertex_uvs[f[0]] + w1 * mesh.vertex_uvs[f[1]] + w2 * mesh.vertex_uvs[f[2]];
      color = color.cwiseProduct(SampleBilinear(plant.texture, uv));
    }
    return (color * (options.ambient + options.diffuse * lambert + through)).cwiseMin(1.0f).cwiseMax(0.0f);
  };

  ThreadPool pool(options.num_threads);
  pool.ParallelFor(0, camera.height, [&](int64_t row_begin, int64_t row_end, int) {
    for (int64_t row = row_begin; row < row_end; ++row) {
      for (int col = 0; col < camera.width; ++col) {
        const size_t i = static_cast<size_t>(row) * camera.width + col;
        // Labels and depth at the pixel centre.
        const Ray centre = PixelRay(camera, cam_from_world, col + 0.5, row + 0.5);
        RayHit hit;
        Eigen::Vector3f sum = Eigen::Vector3f::Zero();
        if (s == 1) {
          sum = shade(centre, &hit);
        } else {
          hit = bvh.Intersect(centre);
          for (int a = 0; a < s; ++a) {
            for (int b = 0; b < s; ++b) {
              sum += shade(PixelRay(camera, cam_from_world, col + (b + 0.5) / s, row + (a + 0.5) / s), nullptr);
            }
          }
          sum /= static_cast<float>(s * s);
        }
        for (int c = 0; c < 3; ++c) image.rgb[3 * i + c] = sum[c];
        if (hit.hit) {
          const int label = mesh.face_labels.empty() ? 0 : mesh.face_labels[hit.face];
          image.labels[i] = static_cast<uint8_t>(std::clamp(label, 0, 255));
          image.depth[i] = static_cast<float>(hit.t * centre.direction.cast<double>().dot(axis));
        }
      }
    }
  });
  return image;
}

}  // namespace plantnerf::synth
