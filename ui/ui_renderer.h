// Draws whole UI frames (ImGui panels + the view picture as a texture) into a GL context: into
// the GLFW window's default framebuffer, or offscreen into a framebuffer object that is read back
// (headless screenshots and the pixel tests, through OSMesa or EGL). Uses Dear ImGui's OpenGL3
// backend compiled in ui/ with IMGUI_IMPL_OPENGL_LOADER_CUSTOM on render/gl_api.h.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/io/heatmap.h"
#include "render/context.h"
#include "render/scene_renderer.h"
#include "ui/app_state.h"
#include "ui/panels.h"
#include "ui/preview_worker.h"
#include "ui/view_image.h"

namespace plantnerf::ui {

// Where the time of one UI frame went, milliseconds (for finding and bounding slow frames).
struct FrameTimings {
  double view_texture = 0;    // recolouring the maps view and uploading it (when it changed)
  double snapshot = 0;        // taking the live run's snapshot (or loading the project's model)
  double preview = 0;         // posting the view to the preview thread, taking a finished level
  double preview_upload = 0;  // uploading a finished preview level (the rays run on that thread)
  double scene = 0;           // 3D view: geometry upload (when it changed) and its draw
  double imgui = 0;           // ImGui::NewFrame + the panels (plots, stats) + ImGui::Render
  double gl_draw = 0;         // clear + the ImGui draw lists (GL commands)
  double finish = 0;          // glFinish: the software rasteriser (llvmpipe) draws here
  double readback = 0;        // glReadPixels + the flip to RGB (offscreen frames)
  double total = 0;           // the whole frame

  // Part i (0 ≤ i < kParts, in the order above, total last): its field name and value.
  static constexpr int kParts = 10;
  const char* Name(int i) const;
  double Value(int i) const;
};

// Owns the ImGui context, the OpenGL3 backend objects (and the GLFW backend for a window), the
// view texture and an offscreen framebuffer. One per GL context; not thread-safe.
class UiRenderer {
 public:
  // Creates the ImGui context in `context` (which must outlive this and be current). For a GLFW
  // context the GLFW backend is installed (input callbacks). Loads DejaVu Sans when present
  // (for α, q̂, ∞, ²), else ImGui's default font.
  explicit UiRenderer(render::Context* context);
  ~UiRenderer();
  UiRenderer(const UiRenderer&) = delete;
  UiRenderer& operator=(const UiRenderer&) = delete;

  // One frame into the window (GLFW) at its framebuffer size; polls events first.
  void RenderWindowFrame(AppState& state, UiOptions& options);
  // One frame offscreen at width × height, read back as RGB (row 0 at the top). The picture
  // lives in the renderer until the next call (no per-frame allocation).
  const Rgb8Image& RenderOffscreen(AppState& state, UiOptions& options, int width, int height);
  // The view picture of the last frame (what the view texture holds).
  const ViewImage& view() const { return view_; }
  // The picture of the last RenderOffscreen (empty before the first).
  const Rgb8Image& last_frame() const { return frame_; }
  // Where the time of the last frame went.
  const FrameTimings& last_timings() const { return timings_; }
  // Blocks until the preview thread has spent the work the frames so far granted it (screenshots
  // and tests; a frame never waits). False when no frame has used the preview yet.
  bool WaitForPreview();

 private:
  void Frame(AppState& state, UiOptions& options, int width, int height, float delta_s);
  void UpdateViewTexture(const AppState& state, const UiOptions& options);
  void EnsureFramebuffer(int width, int height);
  // Ends a frame's timings: total since `start_s`.
  void FinishTimings(double start_s);
  // The 3D scene or the live preview into scene_texture_ for a display of width × height.
  void UpdateSceneTexture(AppState& state, const UiOptions& options, int width, int height);

  render::Context* context_;
  bool glfw_ = false;
  ViewImage view_;
  ViewTexture texture_;
  std::string view_key_;  // what the view texture shows (mode, view, α, colormap)
  unsigned fbo_ = 0, color_rb_ = 0;
  int fbo_width_ = 0, fbo_height_ = 0;
  double last_time_ = 0.0;
  std::unique_ptr<render::SceneRenderer> scene_;         // 3D view (made on first use)
  int64_t uploaded_revision_ = -1;                       // scene_revision of the uploaded geometry
  std::unique_ptr<PreviewWorker> preview_;               // the live preview (made on first use)
  Rgb8Image preview_image_;                              // its newest level taken
  unsigned preview_texture_ = 0;                         // its texture (levels in its corner)
  int preview_texture_width_ = 0, preview_texture_height_ = 0;  // allocated size
  float preview_u1_ = 1.0f, preview_v1_ = 1.0f;          // the shown level's corner
  ViewTexture scene_texture_;                            // what the 3D / preview region draws
  std::shared_ptr<const ModelSnapshot> model_snapshot_;  // the project's trained model
  std::string model_snapshot_project_;                   // which project it belongs to
  std::vector<uint8_t> readback_;                        // RenderOffscreen's RGBA buffer
  Rgb8Image frame_;                                      // RenderOffscreen's result
  FrameTimings timings_;                                 // of the last frame
};

// Writes an RGB picture as PNG, atomically (UserError naming the path on failure).
void SaveRgb8Png(const std::filesystem::path& path, const Rgb8Image& image);

}  // namespace plantnerf::ui
