// Offscreen rasteriser of TriangleMesh through OpenGL (any render::Context): colour with a
// texture or per-vertex colour and simple two-sided Lambert lighting over a plain background,
// plus per-pixel labels (face_labels) and metric depth along the camera z axis.
//
// Cameras are core/geometry cameras exactly: OpenCV axes, pixel (i, j) centred at (i+0.5, j+0.5),
// the GL projection built from fx fy cx cy (distortion is ignored: pinhole). Output images are
// row-major with row 0 at the top, like every image in the project.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"
#include "core/geometry/triangle_mesh.h"
#include "render/context.h"

namespace plantnerf::render {

// Options of MeshRasterizer.
struct RasterOptions {
  Eigen::Vector3f background = Eigen::Vector3f(1.0f, 1.0f, 1.0f);  // colour behind the mesh, [0, 1]
  int msaa_samples = 4;          // colour-pass multisampling (1 = off; clamped to GL_MAX_SAMPLES; labels/depth never use it)
  Eigen::Vector3f light_dir_world = Eigen::Vector3f(0.35f, 0.25f, 0.9f);  // toward the light (normalised)
  float ambient = 0.45f;         // ambient light level
  float diffuse = 0.7f;          // Lambert light level
  float backlight = 0.2f;        // light through thin organs from behind
  bool use_texture = true;       // multiply by the texture when one is set

  // True when every field is in range; otherwise writes why to *error.
  bool IsValid(std::string* error) const;
};

// Renders one mesh at a fixed image size. Not thread-safe; keeps `context` current while used.
class MeshRasterizer {
 public:
  // Creates framebuffers and programs in `context` (which must outlive this). Throws UserError
  // for invalid options or when the driver lacks what is needed.
  MeshRasterizer(Context* context, int width, int height, const RasterOptions& options = {});
  ~MeshRasterizer();
  MeshRasterizer(const MeshRasterizer&) = delete;
  MeshRasterizer& operator=(const MeshRasterizer&) = delete;

  // Uploads a mesh. Indexed when it has vertex normals and no vertex is shared by faces of
  // different labels (synth plants); otherwise as a triangle soup so per-face labels stay exact.
  // Missing normals → face normals; missing colours → 0.7 grey; missing uvs → (0, 0); missing
  // labels → 0.
  void SetMesh(const TriangleMesh& mesh);
  // Sets an RGB8 texture (row 0 at v = 0) sampled with the mesh's uvs (bilinear, mipmapped).
  void SetTexture(int width, int height, const uint8_t* rgb);

  // Renders colour: `rgb` gets width·height·3 bytes.
  void RenderColor(const Camera& camera, const Rigid3& cam_from_world, std::vector<uint8_t>* rgb);
  // Renders labels and depth without antialiasing. `labels` (optional) gets the face label of
  // the nearest surface per pixel (0 where empty, clamped to [0, 255]); `depth` (optional) gets
  // the camera-z distance (0 where empty).
  void RenderLabelsDepth(const Camera& camera, const Rigid3& cam_from_world,
                         std::vector<uint8_t>* labels, std::vector<float>* depth);

  // The 4×4 OpenGL clip-from-camera matrix for an OpenCV camera with the given near/far planes;
  // window pixel centres coincide with core pixel centres and row 0 is the top row (y is not
  // flipped, so winding is mirrored; the rasteriser draws both faces).
  static Eigen::Matrix4d ClipFromCam(const Camera& camera, double near_z, double far_z);

  int width() const { return width_; }
  int height() const { return height_; }

 private:
  void Setup();
  void NearFar(const Rigid3& cam_from_world, double* near_z, double* far_z) const;
  void Draw(unsigned program, const Camera& camera, const Rigid3& cam_from_world);

  Context* context_;
  int width_, height_;
  RasterOptions options_;
  unsigned color_program_ = 0, aux_program_ = 0;
  unsigned vao_ = 0, vbo_ = 0, ebo_ = 0;
  bool indexed_ = false;
  unsigned texture_ = 0;
  bool has_texture_ = false;
  unsigned msaa_fbo_ = 0, msaa_color_rb_ = 0, msaa_depth_rb_ = 0;
  unsigned resolve_fbo_ = 0, resolve_color_rb_ = 0;
  unsigned aux_fbo_ = 0, aux_color_rb_ = 0, aux_depth_rb_ = 0;
  int num_vertices_ = 0;
  Eigen::AlignedBox3f bounds_;
  std::vector<uint8_t> rgba_;
  std::vector<float> aux_;
};

}  // namespace plantnerf::render
