// The viewer's 3D scene through OpenGL: lit triangles with per-vertex colours (the plant mesh),
// unlit triangles (markers such as arrow heads) and coloured line segments (camera frusta, arrow
// shafts), drawn with depth testing into an offscreen colour texture that the UI shows as an
// image. Cameras are core/geometry cameras (OpenCV axes, pinhole, row 0 at the top of the
// texture), so a training camera's view of the mesh lines up with its photograph.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"
#include "render/context.h"

namespace plantnerf::render {

// One batch of vertices for SceneRenderer (flat arrays, 3 floats per vertex).
struct SceneBatch {
  const std::vector<float>* positions = nullptr;   // n×3, world
  const std::vector<float>* normals = nullptr;     // n×3 (lit triangles only; may be null)
  const std::vector<float>* colors = nullptr;      // n×3 in [0, 1]
  const std::vector<uint32_t>* indices = nullptr;  // 3 per triangle or 2 per line segment
};

// Which slot a batch goes into.
enum class SceneSlot {
  kLitTriangles = 0,  // headlight Lambert shading, both faces lit
  kUnlitTriangles,    // flat colour
  kLines,             // GL_LINES
};

// Draws up to one batch per slot. Not thread-safe; one per GL context.
class SceneRenderer {
 public:
  // Creates programs and buffers in `context` (which must outlive this and be current).
  explicit SceneRenderer(Context* context);
  ~SceneRenderer();
  SceneRenderer(const SceneRenderer&) = delete;
  SceneRenderer& operator=(const SceneRenderer&) = delete;

  // Uploads `batch` into `slot` (replacing what was there). An empty batch clears the slot.
  void Upload(SceneSlot slot, const SceneBatch& batch);
  // Renders everything uploaded from `camera` at `cam_from_world` into the texture (resized to
  // camera.width × camera.height) over `background`; near/far planes follow `scene_radius`
  // around `scene_center`. Restores the caller's framebuffer binding and viewport. Returns the
  // texture name.
  unsigned Render(const Camera& camera, const Rigid3& cam_from_world,
                  const Eigen::Vector3f& background, const Eigen::Vector3d& scene_center,
                  double scene_radius);
  // The colour texture (GL_RGBA8; 0 before the first Render).
  unsigned texture() const { return color_texture_; }
  // Reads the last render back as RGB, row 0 at the top (tests).
  std::vector<uint8_t> ReadBack() const;
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  struct Slot {
    unsigned vao = 0, vbo = 0, ebo = 0;
    int count = 0;
  };
  void EnsureTarget(int width, int height);

  Context* context_;
  unsigned lit_program_ = 0, flat_program_ = 0;
  Slot slots_[3];
  unsigned fbo_ = 0, color_texture_ = 0, depth_rb_ = 0;
  int width_ = 0, height_ = 0;
};

}  // namespace plantnerf::render
