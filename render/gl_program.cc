#include "render/gl_program.h"

#include <fmt/format.h>

#include "core/util/check.h"
#include "render/gl_api.h"

namespace plantnerf::render {
namespace {

unsigned CompileShader(GLenum type, const char* source, const char* name) {
  const unsigned shader = glCreateShader(type);
  glShaderSource(shader, 1, &source, nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[4096];
    glGetShaderInfoLog(shader, sizeof(log), nullptr, log);
    glDeleteShader(shader);
    throw UserError(fmt::format("shader {}", name), "does not compile", log, "GLSL 3.30 core");
  }
  return shader;
}

}  // namespace

unsigned LinkProgram(const char* vertex, const char* fragment, const char* name) {
  const unsigned vs = CompileShader(GL_VERTEX_SHADER, vertex, name);
  const unsigned fs = CompileShader(GL_FRAGMENT_SHADER, fragment, name);
  const unsigned program = glCreateProgram();
  glAttachShader(program, vs);
  glAttachShader(program, fs);
  glLinkProgram(program);
  glDeleteShader(vs);
  glDeleteShader(fs);
  GLint ok = 0;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[4096];
    glGetProgramInfoLog(program, sizeof(log), nullptr, log);
    glDeleteProgram(program);
    throw UserError(fmt::format("program {}", name), "does not link", log, "GLSL 3.30 core");
  }
  return program;
}

}  // namespace plantnerf::render
