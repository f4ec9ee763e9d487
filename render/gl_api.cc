#include "render/gl_api.h"

#define PN_GL_FUNCTION(name, upper) extern "C" PFNGL##upper##PROC pn_gl##name = nullptr;
#include "render/gl_functions.inc"
#undef PN_GL_FUNCTION

namespace plantnerf::render {
namespace {
bool g_loaded = false;
}

bool LoadGlFunctions(GlGetProcAddress get_proc, std::string* missing) {
  std::string absent;
#define PN_GL_FUNCTION(name, upper)                                                        \
  pn_gl##name = reinterpret_cast<PFNGL##upper##PROC>(get_proc("gl" #name));                \
  if (!pn_gl##name && std::string(#name) != "ClipControl") absent += (absent.empty() ? "" : ", ") + std::string("gl" #name);
#include "render/gl_functions.inc"
#undef PN_GL_FUNCTION
  if (missing) *missing = absent;
  g_loaded = absent.empty();
  return g_loaded;
}

bool GlFunctionsLoaded() { return g_loaded; }

const char* GlErrorName(GLenum error) {
  switch (error) {
    case GL_NO_ERROR: return "GL_NO_ERROR";
    case GL_INVALID_ENUM: return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE: return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION: return "GL_INVALID_OPERATION";
    case GL_INVALID_FRAMEBUFFER_OPERATION: return "GL_INVALID_FRAMEBUFFER_OPERATION";
    case GL_OUT_OF_MEMORY: return "GL_OUT_OF_MEMORY";
    default: return "unknown GL error";
  }
}

}  // namespace plantnerf::render
