// A CPU ray-casting renderer of synth plants (no OpenGL): the same shading model as the GL
// rasteriser (render::MeshRasterizer: vertex colour × texture × (ambient + diffuse Lambert +
// backlight), two-sided, world-fixed light), so core-only tests can make posed images of a plant
// with exact labels and depth without a GL context. Slower than GL (about 1 µs per ray and sample).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"
#include "core/synth/mesh_bvh.h"
#include "core/synth/plant.h"

namespace plantnerf::synth {

// Options of RaycastRender. The lighting defaults equal render::RasterOptions'.
struct RaycastOptions {
  Eigen::Vector3f background = Eigen::Vector3f(1.0f, 1.0f, 1.0f);  // colour of missed rays, [0, 1]
  Eigen::Vector3f light_dir_world = Eigen::Vector3f(0.35f, 0.25f, 0.9f);  // toward the light
  float ambient = 0.45f;         // ambient light level
  float diffuse = 0.7f;          // Lambert light level
  float backlight = 0.2f;        // light through thin organs from behind
  bool use_texture = true;       // multiply by the plant's texture (bilinear)
  int samples_per_axis = 1;      // s×s stratified samples per pixel (1 = pixel centre only), [1, 8]
  int num_threads = 0;           // 0 = all cores

  // True when every field is in range; otherwise writes why to *error.
  bool IsValid(std::string* error) const;
};

// A rendered view, row-major with row 0 at the top.
struct RaycastImage {
  int width = 0, height = 0;
  std::vector<float> rgb;       // width·height·3 in [0, 1]
  std::vector<uint8_t> labels;  // face label at the pixel centre (0 = background)
  std::vector<float> depth;     // camera-z distance at the pixel centre (0 = background)
};

// Renders `plant` (its mesh must be the one `bvh` was built from) through a pinhole camera
// (distortion is honoured through core/geometry rays). Throws UserError on invalid options.
RaycastImage RaycastRender(const SynthPlant& plant, const MeshBvh& bvh, const Camera& camera,
                           const Rigid3& cam_from_world, const RaycastOptions& options = {});

}  // namespace plantnerf::synth
