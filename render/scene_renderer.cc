#include "render/scene_renderer.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/util/check.h"
#include "render/gl_api.h"
#include "render/gl_program.h"
#include "render/rasterizer.h"

namespace plantnerf::render {
namespace {

// Interleaved vertex: position, normal, colour.
struct Vertex {
  float position[3];
  float normal[3];
  float color[3];
};

constexpr const char* kVertexShader = R"glsl(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec3 a_color;
uniform mat4 u_clip_from_world;
uniform mat4 u_cam_from_world;
out vec3 v_normal_cam;
out vec3 v_color;
void main() {
  gl_Position = u_clip_from_world * vec4(a_position, 1.0);
  v_normal_cam = mat3(u_cam_from_world) * a_normal;
  v_color = a_color;
}
)glsl";

constexpr const char* kLitFragment = R"glsl(#version 330 core
in vec3 v_normal_cam;
in vec3 v_color;
out vec4 frag_color;
void main() {
  // Headlight: the light sits at the eye, both faces lit.
  float lambert = abs(normalize(v_normal_cam).z);
  frag_color = vec4(v_color * (0.35 + 0.65 * lambert), 1.0);
}
)glsl";

constexpr const char* kFlatFragment = R"glsl(#version 330 core
in vec3 v_normal_cam;
in vec3 v_color;
out vec4 frag_color;
void main() { frag_color = vec4(v_color, 1.0); }
)glsl";

void SetMatrix(unsigned program, const char* name, const Eigen::Matrix4d& m) {
  const Eigen::Matrix4f f = m.cast<float>();  // column-major, as GL wants
  glUniformMatrix4fv(glGetUniformLocation(program, name), 1, GL_FALSE, f.data());
}

}  // namespace

SceneRenderer::SceneRenderer(Context* context) : context_(context) {
  THROW_CHECK(context_ != nullptr);
  context_->MakeCurrent();
  lit_program_ = LinkProgram(kVertexShader, kLitFragment, "scene_lit");
  flat_program_ = LinkProgram(kVertexShader, kFlatFragment, "scene_flat");
  for (Slot& s : slots_) {
    glGenVertexArrays(1, &s.vao);
    glGenBuffers(1, &s.vbo);
    glGenBuffers(1, &s.ebo);
    glBindVertexArray(s.vao);
    glBindBuffer(GL_ARRAY_BUFFER, s.vbo);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, s.ebo);
    for (int i = 0; i < 3; ++i) {
      glEnableVertexAttribArray(i);
      glVertexAttribPointer(i, 3, GL_FLOAT, GL_FALSE, sizeof(Vertex),
                            reinterpret_cast<void*>(static_cast<uintptr_t>(i * 3 * sizeof(float))));
    }
    glBindVertexArray(0);
  }
}

SceneRenderer::~SceneRenderer() {
  context_->MakeCurrent();
  for (Slot& s : slots_) {
    glDeleteVertexArrays(1, &s.vao);
    glDeleteBuffers(1, &s.vbo);
    glDeleteBuffers(1, &s.ebo);
  }
  glDeleteProgram(lit_program_);
  glDeleteProgram(flat_program_);
  if (fbo_) glDeleteFramebuffers(1, &fbo_);
  if (color_texture_) glDeleteTextures(1, &color_texture_);
  if (depth_rb_) glDeleteRenderbuffers(1, &depth_rb_);
}

void SceneRenderer::Upload(SceneSlot slot, const SceneBatch& batch) {
  Slot& s = slots_[static_cast<int>(slot)];
  const size_t n = batch.positions ? batch.positions->size() / 3 : 0;
  std::vector<Vertex> vertices(n);
  for (size_t v = 0; v < n; ++v) {
    for (int a = 0; a < 3; ++a) {
      vertices[v].position[a] = (*batch.positions)[3 * v + a];
      vertices[v].normal[a] =
          batch.normals && batch.normals->size() == 3 * n ? (*batch.normals)[3 * v + a] : 0.0f;
      vertices[v].color[a] =
          batch.colors && batch.colors->size() == 3 * n ? (*batch.colors)[3 * v + a] : 0.7f;
    }
  }
  const size_t count = batch.indices && n > 0 ? batch.indices->size() : 0;
  for (size_t i = 0; i < count; ++i) THROW_CHECK_LT((*batch.indices)[i], n);
  context_->MakeCurrent();
  glBindVertexArray(s.vao);
  glBindBuffer(GL_ARRAY_BUFFER, s.vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(Vertex)),
               vertices.empty() ? nullptr : vertices.data(), GL_STATIC_DRAW);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, s.ebo);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(count * sizeof(uint32_t)),
               count ? batch.indices->data() : nullptr, GL_STATIC_DRAW);
  glBindVertexArray(0);
  s.count = static_cast<int>(count);
}

void SceneRenderer::EnsureTarget(int width, int height) {
  if (fbo_ && width == width_ && height == height_) return;
  if (!fbo_) {
    glGenFramebuffers(1, &fbo_);
    glGenTextures(1, &color_texture_);
    glGenRenderbuffers(1, &depth_rb_);
  }
  glBindTexture(GL_TEXTURE_2D, color_texture_);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, width, height, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  glBindRenderbuffer(GL_RENDERBUFFER, depth_rb_);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, color_texture_, 0);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_rb_);
  const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE) {
    throw UserError("scene view", "framebuffer incomplete", fmt::format("0x{:x}", status),
                    "GL_FRAMEBUFFER_COMPLETE");
  }
  width_ = width;
  height_ = height;
}

unsigned SceneRenderer::Render(const Camera& camera, const Rigid3& cam_from_world,
                               const Eigen::Vector3f& background,
                               const Eigen::Vector3d& scene_center, double scene_radius) {
  THROW_CHECK(camera.width > 0 && camera.height > 0);
  context_->MakeCurrent();
  // Errors left by earlier callers are not ours.
  for (int i = 0; i < 16 && glGetError() != GL_NO_ERROR; ++i) {
  }
  GLint previous_fbo = 0, previous_viewport[4] = {0, 0, 0, 0};
  glGetIntegerv(GL_FRAMEBUFFER_BINDING, &previous_fbo);
  glGetIntegerv(GL_VIEWPORT, previous_viewport);
  EnsureTarget(camera.width, camera.height);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  // The UI backend leaves its own state behind: reset what matters here.
  glDisable(GL_SCISSOR_TEST);
  glDisable(GL_BLEND);
  glDisable(GL_CULL_FACE);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDepthMask(GL_TRUE);
  glViewport(0, 0, width_, height_);
  glClearColor(background.x(), background.y(), background.z(), 1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  const double center_z = (cam_from_world * scene_center).z();
  const double radius = std::max(scene_radius, 1e-6);
  const double far_z = std::max(center_z + 2.0 * radius, 1e-3);
  const double near_z = std::max(center_z - 2.0 * radius, far_z * 1e-4);
  const Eigen::Matrix4d cam = cam_from_world.ToMatrix4();
  const Eigen::Matrix4d clip = MeshRasterizer::ClipFromCam(camera, near_z, far_z) * cam;
  for (int i = 0; i < 3; ++i) {
    const Slot& s = slots_[i];
    if (s.count == 0) continue;
    const unsigned program = i == 0 ? lit_program_ : flat_program_;
    glUseProgram(program);
    SetMatrix(program, "u_clip_from_world", clip);
    SetMatrix(program, "u_cam_from_world", cam);
    glBindVertexArray(s.vao);
    glDrawElements(i == 2 ? GL_LINES : GL_TRIANGLES, s.count, GL_UNSIGNED_INT, nullptr);
  }
  glBindVertexArray(0);
  glUseProgram(0);
  glDisable(GL_DEPTH_TEST);
  glBindFramebuffer(GL_FRAMEBUFFER, static_cast<GLuint>(previous_fbo));
  glViewport(previous_viewport[0], previous_viewport[1], previous_viewport[2],
             previous_viewport[3]);
  const GLenum err = glGetError();
  if (err != GL_NO_ERROR) {
    throw UserError("OpenGL", "scene render failed", fmt::format("0x{:x}", err));
  }
  return color_texture_;
}

std::vector<uint8_t> SceneRenderer::ReadBack() const {
  std::vector<uint8_t> rgba(static_cast<size_t>(width_) * height_ * 4), rgb;
  if (!fbo_) return rgb;
  context_->MakeCurrent();
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glReadPixels(0, 0, width_, height_, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  rgb.resize(static_cast<size_t>(width_) * height_ * 3);
  for (size_t i = 0; i < rgb.size() / 3; ++i) {
    for (int c = 0; c < 3; ++c) rgb[3 * i + c] = rgba[4 * i + c];
  }
  return rgb;
}

}  // namespace plantnerf::render
