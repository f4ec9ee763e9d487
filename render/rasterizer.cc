#include "render/rasterizer.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/util/check.h"
#include "render/gl_api.h"
#include "render/gl_program.h"
#include "render/shaders_embedded.h"

namespace plantnerf::render {
namespace {

// Interleaved soup vertex: position, normal, colour, uv, label.
struct SoupVertex {
  float position[3];
  float normal[3];
  float color[3];
  float uv[2];
  float label;
};

void CheckFramebuffer(const char* what) {
  const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE) {
    throw UserError("OpenGL framebuffer", fmt::format("{} is incomplete", what),
                    fmt::format("0x{:x}", status), "GL_FRAMEBUFFER_COMPLETE");
  }
}

void SetMatrix(unsigned program, const char* name, const Eigen::Matrix4d& m) {
  const Eigen::Matrix4f f = m.cast<float>();  // column-major, as GL expects
  glUniformMatrix4fv(glGetUniformLocation(program, name), 1, GL_FALSE, f.data());
}

}  // namespace

bool RasterOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (!(background.array() >= 0).all() || !(background.array() <= 1).all()) return fail("background must be in [0, 1]");
  if (msaa_samples < 1 || msaa_samples > 16) return fail(fmt::format("msaa_samples must be in [1, 16] (got {})", msaa_samples));
  if (!(light_dir_world.norm() > 0) || !light_dir_world.allFinite()) return fail("light_dir_world must be a non-zero vector");
  if (!(ambient >= 0 && diffuse >= 0 && backlight >= 0)) return fail("light levels must be >= 0");
  return true;
}

MeshRasterizer::MeshRasterizer(Context* context, int width, int height, const RasterOptions& options)
    : context_(context), width_(width), height_(height), options_(options) {
  THROW_CHECK(context != nullptr);
  std::string error;
  if (!options.IsValid(&error)) throw UserError("raster options", error);
  if (width <= 0 || height <= 0 || width > 16384 || height > 16384) {
    throw UserError("raster size", "image size out of range", fmt::format("{}x{}", width, height), "1..16384");
  }
  options_.light_dir_world.normalize();
  Setup();
}

MeshRasterizer::~MeshRasterizer() {
  try {
    context_->MakeCurrent();
  } catch (...) {
    return;
  }
  const unsigned fbos[] = {msaa_fbo_, resolve_fbo_, aux_fbo_};
  glDeleteFramebuffers(3, fbos);
  const unsigned rbs[] = {msaa_color_rb_, msaa_depth_rb_, resolve_color_rb_, aux_color_rb_, aux_depth_rb_};
  glDeleteRenderbuffers(5, rbs);
  glDeleteBuffers(1, &vbo_);
  glDeleteBuffers(1, &ebo_);
  glDeleteVertexArrays(1, &vao_);
  if (texture_) glDeleteTextures(1, &texture_);
  glDeleteProgram(color_program_);
  glDeleteProgram(aux_program_);
}

void MeshRasterizer::Setup() {
  context_->MakeCurrent();
  color_program_ = LinkProgram(shaders::kMeshVert, shaders::kMeshColorFrag, "mesh_color");
  aux_program_ = LinkProgram(shaders::kMeshVert, shaders::kMeshAuxFrag, "mesh_aux");
  glGenVertexArrays(1, &vao_);
  glGenBuffers(1, &vbo_);
  glGenBuffers(1, &ebo_);
  glBindVertexArray(vao_);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ebo_);
  const GLsizei stride = sizeof(SoupVertex);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void*>(offsetof(SoupVertex, position)));
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void*>(offsetof(SoupVertex, normal)));
  glVertexAttribPointer(2, 3, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void*>(offsetof(SoupVertex, color)));
  glVertexAttribPointer(3, 2, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void*>(offsetof(SoupVertex, uv)));
  glVertexAttribPointer(4, 1, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void*>(offsetof(SoupVertex, label)));
  for (int i = 0; i < 5; ++i) glEnableVertexAttribArray(i);
  glBindVertexArray(0);

  auto renderbuffer = [&](GLenum format, int samples) {
    unsigned rb = 0;
    glGenRenderbuffers(1, &rb);
    glBindRenderbuffer(GL_RENDERBUFFER, rb);
    if (samples > 1) glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, format, width_, height_);
    else glRenderbufferStorage(GL_RENDERBUFFER, format, width_, height_);
    return rb;
  };
  // Clamp the multisampling to what the driver offers (llvmpipe: 4).
  GLint max_samples = 1;
  glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
  options_.msaa_samples = std::clamp(options_.msaa_samples, 1, std::max(1, static_cast<int>(max_samples)));
  const int samples = options_.msaa_samples;
  msaa_color_rb_ = renderbuffer(GL_RGBA8, samples);
  msaa_depth_rb_ = renderbuffer(GL_DEPTH_COMPONENT24, samples);
  glGenFramebuffers(1, &msaa_fbo_);
  glBindFramebuffer(GL_FRAMEBUFFER, msaa_fbo_);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, msaa_color_rb_);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, msaa_depth_rb_);
  CheckFramebuffer("colour framebuffer");
  if (samples > 1) {
    resolve_color_rb_ = renderbuffer(GL_RGBA8, 1);
    glGenFramebuffers(1, &resolve_fbo_);
    glBindFramebuffer(GL_FRAMEBUFFER, resolve_fbo_);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, resolve_color_rb_);
    CheckFramebuffer("resolve framebuffer");
  }
  aux_color_rb_ = renderbuffer(GL_RGBA32F, 1);
  aux_depth_rb_ = renderbuffer(GL_DEPTH_COMPONENT24, 1);
  glGenFramebuffers(1, &aux_fbo_);
  glBindFramebuffer(GL_FRAMEBUFFER, aux_fbo_);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, aux_color_rb_);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, aux_depth_rb_);
  CheckFramebuffer("label/depth framebuffer");
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  const GLenum err = glGetError();
  if (err != GL_NO_ERROR) throw UserError("OpenGL", "rasteriser set-up failed", GlErrorName(err));
}

void MeshRasterizer::SetMesh(const TriangleMesh& mesh) {
  std::string why;
  if (!mesh.IsConsistent(&why)) throw UserError("mesh", "inconsistent mesh", why, "matching attribute sizes");
  bounds_.setEmpty();
  for (const auto& p : mesh.vertices) bounds_.extend(p);
  auto fill = [&](SoupVertex* s, int v, const Eigen::Vector3f& n, float label) {
    const Eigen::Vector3f& p = mesh.vertices[v];
    const Eigen::Vector3f c = mesh.vertex_colors.empty() ? Eigen::Vector3f::Constant(0.7f) : mesh.vertex_colors[v];
    const Eigen::Vector2f uv = mesh.vertex_uvs.empty() ? Eigen::Vector2f::Zero() : mesh.vertex_uvs[v];
    for (int a = 0; a < 3; ++a) {
      s->position[a] = p[a];
      s->normal[a] = std::isfinite(n[a]) ? n[a] : 0.0f;
      s->color[a] = c[a];
    }
    s->uv[0] = uv.x();
    s->uv[1] = uv.y();
    s->label = label;
  };
  // Indexed drawing (each vertex shaded once) when the mesh has vertex normals and every
  // vertex's faces share one label — true for synth plants, whose organs share no vertices.
  std::vector<int> vertex_label(mesh.NumVertices(), -1);
  bool indexed = !mesh.vertex_normals.empty();
  for (size_t f = 0; f < mesh.NumFaces() && indexed; ++f) {
    const int label = mesh.face_labels.empty() ? 0 : mesh.face_labels[f];
    for (int k = 0; k < 3; ++k) {
      int& l = vertex_label[mesh.faces[f][k]];
      if (l >= 0 && l != label) indexed = false;
      l = label;
    }
  }
  std::vector<SoupVertex> vertices;
  std::vector<uint32_t> indices;
  if (indexed) {
    vertices.resize(mesh.NumVertices());
    for (size_t v = 0; v < mesh.NumVertices(); ++v) {
      fill(&vertices[v], static_cast<int>(v), mesh.vertex_normals[v], static_cast<float>(std::max(vertex_label[v], 0)));
    }
    indices.reserve(mesh.NumFaces() * 3);
    for (const auto& f : mesh.faces) {
      for (int k = 0; k < 3; ++k) indices.push_back(static_cast<uint32_t>(f[k]));
    }
  } else {
    vertices.resize(mesh.NumFaces() * 3);
    for (size_t f = 0; f < mesh.NumFaces(); ++f) {
      const auto& tri = mesh.faces[f];
      const Eigen::Vector3f face_normal =
          (mesh.vertices[tri[1]] - mesh.vertices[tri[0]]).cross(mesh.vertices[tri[2]] - mesh.vertices[tri[0]]).normalized();
      const float label = mesh.face_labels.empty() ? 0.0f : static_cast<float>(mesh.face_labels[f]);
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3f n = mesh.vertex_normals.empty() ? face_normal : mesh.vertex_normals[tri[k]];
        fill(&vertices[3 * f + k], tri[k], n, label);
      }
    }
  }
  context_->MakeCurrent();
  glBindVertexArray(vao_);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(SoupVertex)), vertices.data(), GL_STATIC_DRAW);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ebo_);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(indices.size() * sizeof(uint32_t)),
               indices.empty() ? nullptr : indices.data(), GL_STATIC_DRAW);
  glBindVertexArray(0);
  indexed_ = indexed;
  num_vertices_ = static_cast<int>(indexed ? indices.size() : vertices.size());
}

void MeshRasterizer::SetTexture(int width, int height, const uint8_t* rgb) {
  THROW_CHECK(width > 0 && height > 0 && rgb != nullptr);
  context_->MakeCurrent();
  if (!texture_) glGenTextures(1, &texture_);
  glBindTexture(GL_TEXTURE_2D, texture_);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, width, height, 0, GL_RGB, GL_UNSIGNED_BYTE, rgb);
  glGenerateMipmap(GL_TEXTURE_2D);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  has_texture_ = true;
}

Eigen::Matrix4d MeshRasterizer::ClipFromCam(const Camera& camera, double near_z, double far_z) {
  const double w = camera.width, h = camera.height;
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  m(0, 0) = 2.0 * camera.fx / w;
  m(0, 2) = 2.0 * camera.cx / w - 1.0;
  m(1, 1) = 2.0 * camera.fy / h;
  m(1, 2) = 2.0 * camera.cy / h - 1.0;
  m(2, 2) = (far_z + near_z) / (far_z - near_z);
  m(2, 3) = -2.0 * far_z * near_z / (far_z - near_z);
  m(3, 2) = 1.0;
  return m;
}

void MeshRasterizer::NearFar(const Rigid3& cam_from_world, double* near_z, double* far_z) const {
  double z_min = 1e30, z_max = -1e30;
  if (bounds_.isEmpty()) {
    *near_z = 0.01;
    *far_z = 100.0;
    return;
  }
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d corner = bounds_.corner(static_cast<Eigen::AlignedBox3f::CornerType>(c)).cast<double>();
    const double z = (cam_from_world * corner).z();
    z_min = std::min(z_min, z);
    z_max = std::max(z_max, z);
  }
  *far_z = std::max(z_max * 1.01, 1e-3);
  *near_z = std::max(z_min * 0.99, *far_z * 1e-4);
}

void MeshRasterizer::Draw(unsigned program, const Camera& camera, const Rigid3& cam_from_world) {
  double near_z, far_z;
  NearFar(cam_from_world, &near_z, &far_z);
  const Eigen::Matrix4d cam = cam_from_world.ToMatrix4();
  glUseProgram(program);
  SetMatrix(program, "u_clip_from_world", ClipFromCam(camera, near_z, far_z) * cam);
  SetMatrix(program, "u_cam_from_world", cam);
  if (program == color_program_) {
    const Eigen::Vector3f eye = CameraCenterInWorld(cam_from_world).cast<float>();
    glUniform3f(glGetUniformLocation(program, "u_eye_world"), eye.x(), eye.y(), eye.z());
    const Eigen::Vector3f& l = options_.light_dir_world;
    glUniform3f(glGetUniformLocation(program, "u_light_dir_world"), l.x(), l.y(), l.z());
    glUniform1f(glGetUniformLocation(program, "u_ambient"), options_.ambient);
    glUniform1f(glGetUniformLocation(program, "u_diffuse"), options_.diffuse);
    glUniform1f(glGetUniformLocation(program, "u_backlight"), options_.backlight);
    const bool tex = has_texture_ && options_.use_texture;
    glUniform1i(glGetUniformLocation(program, "u_use_texture"), tex ? 1 : 0);
    glUniform1i(glGetUniformLocation(program, "u_texture"), 0);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, tex ? texture_ : 0);
  }
  glViewport(0, 0, width_, height_);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDisable(GL_CULL_FACE);
  glDisable(GL_BLEND);
  glBindVertexArray(vao_);
  if (indexed_) {
    glDrawElements(GL_TRIANGLES, num_vertices_, GL_UNSIGNED_INT, nullptr);
  } else {
    glDrawArrays(GL_TRIANGLES, 0, num_vertices_);
  }
  glBindVertexArray(0);
}

void MeshRasterizer::RenderColor(const Camera& camera, const Rigid3& cam_from_world, std::vector<uint8_t>* rgb) {
  THROW_CHECK(camera.width == width_ && camera.height == height_);
  context_->MakeCurrent();
  glBindFramebuffer(GL_FRAMEBUFFER, msaa_fbo_);
  const Eigen::Vector3f& bg = options_.background;
  glClearColor(bg.x(), bg.y(), bg.z(), 1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  if (options_.msaa_samples > 1) glEnable(GL_MULTISAMPLE);
  Draw(color_program_, camera, cam_from_world);
  if (options_.msaa_samples > 1) {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, msaa_fbo_);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, resolve_fbo_);
    glBlitFramebuffer(0, 0, width_, height_, 0, 0, width_, height_, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    glBindFramebuffer(GL_FRAMEBUFFER, resolve_fbo_);
  }
  rgba_.resize(static_cast<size_t>(width_) * height_ * 4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, width_, height_, GL_RGBA, GL_UNSIGNED_BYTE, rgba_.data());
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  const GLenum err = glGetError();
  if (err != GL_NO_ERROR) throw UserError("OpenGL", "colour render failed", GlErrorName(err));
  const size_t n = static_cast<size_t>(width_) * height_;
  rgb->resize(n * 3);
  for (size_t i = 0; i < n; ++i) {
    (*rgb)[3 * i] = rgba_[4 * i];
    (*rgb)[3 * i + 1] = rgba_[4 * i + 1];
    (*rgb)[3 * i + 2] = rgba_[4 * i + 2];
  }
}

void MeshRasterizer::RenderLabelsDepth(const Camera& camera, const Rigid3& cam_from_world,
                                       std::vector<uint8_t>* labels, std::vector<float>* depth) {
  THROW_CHECK(camera.width == width_ && camera.height == height_);
  context_->MakeCurrent();
  glBindFramebuffer(GL_FRAMEBUFFER, aux_fbo_);
  const float zero[4] = {0, 0, 0, 0};
  glClearBufferfv(GL_COLOR, 0, zero);
  glClear(GL_DEPTH_BUFFER_BIT);
  Draw(aux_program_, camera, cam_from_world);
  aux_.resize(static_cast<size_t>(width_) * height_ * 4);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  glReadPixels(0, 0, width_, height_, GL_RGBA, GL_FLOAT, aux_.data());
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  const GLenum err = glGetError();
  if (err != GL_NO_ERROR) throw UserError("OpenGL", "label/depth render failed", GlErrorName(err));
  const size_t n = static_cast<size_t>(width_) * height_;
  if (labels) labels->resize(n);
  if (depth) depth->resize(n);
  for (size_t i = 0; i < n; ++i) {
    const bool covered = aux_[4 * i + 2] > 0.5f;
    if (labels) {
      (*labels)[i] = covered ? static_cast<uint8_t>(std::clamp(std::lround(aux_[4 * i + 1]), 0L, 255L)) : 0;
    }
    if (depth) (*depth)[i] = covered ? aux_[4 * i] : 0.0f;
  }
}

}  // namespace plantnerf::render
