#include "ui/ui_renderer.h"

#include "core/project/layout.h"
#include "render/gl_api.h"  // before GLFW: its GL/gl.h would hide glcorearb's typedefs

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <fmt/format.h>
#include <imgui.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <system_error>

#include "core/io/image.h"
#include "core/util/check.h"

namespace plantnerf::ui {
namespace {

constexpr const char* kFontPath = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

double NowSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Adds the milliseconds since the last Lap() (or construction) to a part.
class Lap {
 public:
  Lap() : t_(NowSeconds()) {}
  void To(double* part) {
    const double now = NowSeconds();
    *part += 1000.0 * (now - t_);
    t_ = now;
  }

 private:
  double t_;
};

}  // namespace

const char* FrameTimings::Name(int i) const {
  static const char* kNames[kParts] = {"view_texture", "snapshot", "preview", "preview_upload",
                                       "scene",        "imgui",    "gl_draw", "finish",
                                       "readback",     "total"};
  return i >= 0 && i < kParts ? kNames[i] : "";
}

double FrameTimings::Value(int i) const {
  const double v[kParts] = {view_texture, snapshot, preview, preview_upload, scene,
                            imgui,        gl_draw,  finish,  readback,       total};
  return i >= 0 && i < kParts ? v[i] : 0.0;
}

UiRenderer::UiRenderer(render::Context* context) : context_(context) {
  context_->MakeCurrent();
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGuiIO& io = ImGui::GetIO();
  io.IniFilename = nullptr;  // no imgui.ini next to the user's files
  std::error_code ec;
  if (std::filesystem::exists(kFontPath, ec)) {
    static const ImWchar kRanges[] = {0x0020, 0x00FF,  // Basic Latin + Latin-1 (², ±)
                                      0x0300, 0x03FF,  // combining marks (q̂), Greek (α)
                                      0x2200, 0x22FF,  // maths (∞, ≤)
                                      0};
    io.Fonts->AddFontFromFileTTF(kFontPath, 15.0f, nullptr, kRanges);
  }
  ImGui::StyleColorsDark();
  glfw_ = context_->glfw_window() != nullptr;
  if (glfw_) ImGui_ImplGlfw_InitForOpenGL(context_->glfw_window(), true);
  if (!ImGui_ImplOpenGL3_Init("#version 330 core")) {
    throw UserError("viewer", "Dear ImGui's OpenGL3 backend failed to initialise",
                    context_->Description(), "an OpenGL ≥ 3.3 core context");
  }
  last_time_ = NowSeconds();
}

UiRenderer::~UiRenderer() {
  context_->MakeCurrent();
  if (texture_.texture != 0) {
    const GLuint t = static_cast<GLuint>(texture_.texture);
    glDeleteTextures(1, &t);
  }
  scene_.reset();
  if (preview_texture_ != 0) glDeleteTextures(1, &preview_texture_);
  if (fbo_ != 0) glDeleteFramebuffers(1, &fbo_);
  if (color_rb_ != 0) glDeleteRenderbuffers(1, &color_rb_);
  ImGui_ImplOpenGL3_Shutdown();
  if (glfw_) ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
}

void UiRenderer::UpdateViewTexture(const AppState& state, const UiOptions& options) {
  const std::string key = fmt::format("{}|{}|{}|{}|{}|{}", state.project.root.string(),
                                      state.maps.current_view, static_cast<int>(state.mode), state.interval.alpha,
                                      static_cast<int>(options.colormap), state.interval.q_hat);
  if (key == view_key_ && texture_.texture != 0) return;
  view_key_ = key;
  view_ = ComposeViewImage(state, options.colormap);
  GLuint tex = static_cast<GLuint>(texture_.texture);
  if (tex == 0) {
    glGenTextures(1, &tex);
    texture_.texture = tex;
  }
  glBindTexture(GL_TEXTURE_2D, tex);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  if (view_.image.width == texture_.width && view_.image.height == texture_.height) {
    // Same size (an α or mode change): overwrite in place, no reallocation.
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, view_.image.width, view_.image.height, GL_RGB,
                    GL_UNSIGNED_BYTE, view_.image.rgb.data());
    return;
  }
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, view_.image.width, view_.image.height, 0, GL_RGB,
               GL_UNSIGNED_BYTE, view_.image.rgb.data());
  texture_.width = view_.image.width;
  texture_.height = view_.image.height;
}

void UiRenderer::UpdateSceneTexture(AppState& state, const UiOptions& options, int width,
                                    int height) {
  const ScreenRect region =
      ViewRegionRect(options, static_cast<float>(width), static_cast<float>(height));
  const int rw = std::max(16, static_cast<int>(region.max_x - region.min_x));
  const int rh = std::max(16, static_cast<int>(region.max_y - region.min_y));
  const Camera camera = state.scene.orbit.Intrinsics(rw, rh);
  const Rigid3 cam_from_world = state.scene.orbit.CamFromWorld();
  Lap lap;
  if (state.view_kind == ViewKind::kScene) {
    if (!scene_) scene_ = std::make_unique<render::SceneRenderer>(context_);
    if (uploaded_revision_ != state.scene.revision) {
      const SceneGeometry g = BuildSceneGeometry(state.scene.data, state.scene.options);
      scene_->Upload(render::SceneSlot::kLitTriangles,
                     {&g.mesh.positions, &g.mesh.normals, &g.mesh.colors, &g.mesh.indices});
      scene_->Upload(render::SceneSlot::kUnlitTriangles,
                     {&g.markers.positions, nullptr, &g.markers.colors, &g.markers.indices});
      scene_->Upload(render::SceneSlot::kLines,
                     {&g.lines.positions, nullptr, &g.lines.colors, &g.lines.indices});
      state.scene.has_colorbar = g.has_colorbar;
      state.scene.min_value = g.min_value;
      state.scene.max_value = g.max_value;
      state.scene.guidance_min_score = g.guidance_min_score;
      state.scene.guidance_max_score = g.guidance_max_score;
      state.scene.guidance_label = g.guidance_label;
      uploaded_revision_ = state.scene.revision;
    }
    // Near / far planes must hold the cameras too, not only the plant.
    const double radius =
        1.5 * state.scene.data.scale + (state.scene.orbit.Eye() - state.scene.data.center_in_world).norm();
    scene_texture_.texture =
        scene_->Render(camera, cam_from_world, Eigen::Vector3f(0.1f, 0.1f, 0.12f),
                       state.scene.data.center_in_world, radius);
    scene_texture_.width = rw;
    scene_texture_.height = rh;
    scene_texture_.u1 = scene_texture_.v1 = 1.0f;
    lap.To(&timings_.scene);
    return;
  }
  if (state.view_kind != ViewKind::kPreview) return;
  // The snapshot: the live run's, else the project's trained model (loaded once).
  std::shared_ptr<const ModelSnapshot> snapshot = state.training.live ? state.training.live->Snapshot() : nullptr;
  if (!snapshot && state.project.stages.model) {
    if (model_snapshot_project_ != state.project.root.string()) {
      model_snapshot_project_ = state.project.root.string();
      model_snapshot_.reset();
      try {
        model_snapshot_ = LoadModelSnapshot(project::ProjectLayout(state.project.root).CheckpointFile());
      } catch (const std::exception& e) {
        state.status = e.what();
      }
    }
    snapshot = model_snapshot_;
  }
  lap.To(&timings_.snapshot);
  // The rays run on the preview thread: this frame posts the view and takes a finished level.
  if (snapshot && state.preview.enabled) {
    if (!preview_) preview_ = std::make_unique<PreviewWorker>();
    preview_->Request(camera, cam_from_world, snapshot, state.preview.options);
  }
  PreviewStatus status;
  const bool changed = preview_ && preview_->Take(&preview_image_, &status);
  lap.To(&timings_.preview);
  if (changed) {
    // Every level goes into the corner of one texture that only grows (to the final level's
    // size after the first pass): no reallocation per level, and the rasteriser's shader
    // variants (llvmpipe keys them on texture state) stay the same, so no frame pays a compile.
    const Rgb8Image& img = preview_image_;
    if (preview_texture_ == 0) glGenTextures(1, &preview_texture_);
    glBindTexture(GL_TEXTURE_2D, preview_texture_);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    if (img.width > preview_texture_width_ || img.height > preview_texture_height_) {
      preview_texture_width_ = std::max(preview_texture_width_, img.width);
      preview_texture_height_ = std::max(preview_texture_height_, img.height);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
      glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, preview_texture_width_, preview_texture_height_, 0,
                   GL_RGB, GL_UNSIGNED_BYTE, nullptr);
    }
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, img.width, img.height, GL_RGB, GL_UNSIGNED_BYTE,
                    img.rgb.data());
    // Half a texel in from the picture's edge: linear filtering never reads past it.
    preview_u1_ = (img.width - 0.5f) / preview_texture_width_;
    preview_v1_ = (img.height - 0.5f) / preview_texture_height_;
    lap.To(&timings_.preview_upload);
  }
  state.preview.ms = status.last_ms;
  state.preview.level = status.shown_level;
  state.preview.complete = status.complete;
  state.preview.step = status.image_step;
  scene_texture_.texture = preview_texture_;
  scene_texture_.u1 = preview_u1_;
  scene_texture_.v1 = preview_v1_;
  // Drawn at the view's aspect (the preview levels are smaller copies of it).
  scene_texture_.width = rw;
  scene_texture_.height = rh;
}

void UiRenderer::Frame(AppState& state, UiOptions& options, int width, int height, float delta_s) {
  const double t0 = NowSeconds();
  Lap lap;
  UpdateViewTexture(state, options);
  lap.To(&timings_.view_texture);
  UpdateSceneTexture(state, options, width, height);
  lap = Lap();
  ImGui_ImplOpenGL3_NewFrame();
  if (glfw_) ImGui_ImplGlfw_NewFrame();
  ImGuiIO& io = ImGui::GetIO();
  if (!glfw_) {
    io.DisplaySize = ImVec2(static_cast<float>(width), static_cast<float>(height));
    io.DisplayFramebufferScale = ImVec2(1, 1);
    io.DeltaTime = delta_s > 0 ? delta_s : 1.0f / 60.0f;
  }
  ImGui::NewFrame();
  DrawUi(view_, texture_, scene_texture_, state, options);
  ImGui::Render();
  lap.To(&timings_.imgui);
  // A change made by a panel shows in this frame: recolour before drawing.
  UpdateViewTexture(state, options);
  lap.To(&timings_.view_texture);
  glViewport(0, 0, width, height);
  glClearColor(0.12f, 0.12f, 0.14f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT);
  ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
  lap.To(&timings_.gl_draw);
  state.last_frame_ms = 1000.0 * (NowSeconds() - t0);
}

void UiRenderer::RenderWindowFrame(AppState& state, UiOptions& options) {
  THROW_CHECK(glfw_);
  glfwPollEvents();
  int w = 0, h = 0;
  glfwGetFramebufferSize(context_->glfw_window(), &w, &h);
  const double now = NowSeconds();
  timings_ = FrameTimings();
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  Frame(state, options, w, h, static_cast<float>(now - last_time_));
  last_time_ = now;
  Lap lap;
  context_->SwapBuffers();
  lap.To(&timings_.finish);
  FinishTimings(now);
}

void UiRenderer::FinishTimings(double start_s) {
  timings_.total = 1000.0 * (NowSeconds() - start_s);
}

bool UiRenderer::WaitForPreview() {
  if (!preview_) return false;
  preview_->WaitIdle();
  return true;
}

void UiRenderer::EnsureFramebuffer(int width, int height) {
  if (fbo_ != 0 && width == fbo_width_ && height == fbo_height_) return;
  if (fbo_ == 0) glGenFramebuffers(1, &fbo_);
  if (color_rb_ == 0) glGenRenderbuffers(1, &color_rb_);
  glBindRenderbuffer(GL_RENDERBUFFER, color_rb_);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_rb_);
  const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE) {
    throw UserError("viewer", "offscreen framebuffer incomplete", fmt::format("0x{:x}", status),
                    "GL_FRAMEBUFFER_COMPLETE");
  }
  fbo_width_ = width;
  fbo_height_ = height;
}

const Rgb8Image& UiRenderer::RenderOffscreen(AppState& state, UiOptions& options, int width,
                                             int height) {
  if (width <= 0 || height <= 0) {
    throw UserError("--width/--height", "screenshot size must be positive",
                    fmt::format("{}x{}", width, height), "> 0");
  }
  const double t0 = NowSeconds();
  timings_ = FrameTimings();
  context_->MakeCurrent();
  EnsureFramebuffer(width, height);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  Frame(state, options, width, height, 1.0f / 60.0f);
  Lap lap;
  glFinish();
  lap.To(&timings_.finish);
  // One read-back buffer for all frames: a fresh 4 MB vector per frame costs page faults.
  std::vector<uint8_t>& rgba = readback_;
  rgba.resize(static_cast<size_t>(width) * height * 4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  Rgb8Image& out = frame_;
  out.width = width;
  out.height = height;
  out.rgb.resize(static_cast<size_t>(width) * height * 3);
  for (int y = 0; y < height; ++y) {
    const uint8_t* src = rgba.data() + static_cast<size_t>(height - 1 - y) * width * 4;
    uint8_t* dst = out.rgb.data() + static_cast<size_t>(y) * width * 3;
    for (int x = 0; x < width; ++x) {
      dst[3 * x] = src[4 * x];
      dst[3 * x + 1] = src[4 * x + 1];
      dst[3 * x + 2] = src[4 * x + 2];
    }
  }
  lap.To(&timings_.readback);
  FinishTimings(t0);
  return out;
}

void SaveRgb8Png(const std::filesystem::path& path, const Rgb8Image& image) {
  Image out(image.width, image.height, 3);
  for (size_t i = 0; i < image.rgb.size(); ++i) out.pixels[i] = image.rgb[i] / 255.0f;
  SaveImage(path, out);
}

}  // namespace plantnerf::ui
