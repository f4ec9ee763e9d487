// EGL surfaceless backend, loaded with dlopen (libEGL.so.1, glvnd or Mesa).
#include <dlfcn.h>

#define EGL_NO_PROTOTYPES 1
#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <fmt/format.h>

#include "core/util/check.h"
#include "render/context_backends.h"

namespace plantnerf::render::internal {
namespace {

struct EglLibrary {
  void* handle = nullptr;
  PFNEGLGETPROCADDRESSPROC get_proc = nullptr;
  PFNEGLGETDISPLAYPROC get_display = nullptr;
  PFNEGLINITIALIZEPROC initialize = nullptr;
  PFNEGLCHOOSECONFIGPROC choose_config = nullptr;
  PFNEGLBINDAPIPROC bind_api = nullptr;
  PFNEGLCREATECONTEXTPROC create_context = nullptr;
  PFNEGLDESTROYCONTEXTPROC destroy_context = nullptr;
  PFNEGLMAKECURRENTPROC make_current = nullptr;
  PFNEGLGETERRORPROC get_error = nullptr;
  PFNEGLQUERYSTRINGPROC query_string = nullptr;
  PFNEGLGETPLATFORMDISPLAYEXTPROC get_platform_display = nullptr;
  std::string error;
};

const EglLibrary& Library() {
  static const EglLibrary lib = [] {
    EglLibrary l;
    for (const char* name : {"libEGL.so.1", "libEGL.so"}) {
      l.handle = dlopen(name, RTLD_NOW | RTLD_LOCAL);
      if (l.handle) break;
    }
    if (!l.handle) {
      l.error = "libEGL.so.1 not found (install the Debian packages libegl1 and libegl-mesa0)";
      return l;
    }
    auto sym = [&](const char* n) { return dlsym(l.handle, n); };
    l.get_proc = reinterpret_cast<PFNEGLGETPROCADDRESSPROC>(sym("eglGetProcAddress"));
    l.get_display = reinterpret_cast<PFNEGLGETDISPLAYPROC>(sym("eglGetDisplay"));
    l.initialize = reinterpret_cast<PFNEGLINITIALIZEPROC>(sym("eglInitialize"));
    l.choose_config = reinterpret_cast<PFNEGLCHOOSECONFIGPROC>(sym("eglChooseConfig"));
    l.bind_api = reinterpret_cast<PFNEGLBINDAPIPROC>(sym("eglBindAPI"));
    l.create_context = reinterpret_cast<PFNEGLCREATECONTEXTPROC>(sym("eglCreateContext"));
    l.destroy_context = reinterpret_cast<PFNEGLDESTROYCONTEXTPROC>(sym("eglDestroyContext"));
    l.make_current = reinterpret_cast<PFNEGLMAKECURRENTPROC>(sym("eglMakeCurrent"));
    l.get_error = reinterpret_cast<PFNEGLGETERRORPROC>(sym("eglGetError"));
    l.query_string = reinterpret_cast<PFNEGLQUERYSTRINGPROC>(sym("eglQueryString"));
    if (!l.get_proc || !l.get_display || !l.initialize || !l.choose_config || !l.bind_api ||
        !l.create_context || !l.destroy_context || !l.make_current || !l.get_error) {
      l.error = "libEGL lacks core EGL 1.4 functions";
      return l;
    }
    l.get_platform_display =
        reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(l.get_proc("eglGetPlatformDisplayEXT"));
    return l;
  }();
  return lib;
}

class EglContext final : public Context {
 public:
  EglContext(EGLDisplay display, EGLContext context) : display_(display), context_(context) {}
  ~EglContext() override {
    ForgetLoadedContext(this);
    Library().make_current(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    Library().destroy_context(display_, context_);
  }
  Backend backend() const override { return Backend::kEgl; }
  void MakeCurrent() override {
    if (!Library().make_current(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_)) {
      throw UserError("EGL", "eglMakeCurrent failed", fmt::format("0x{:x}", Library().get_error()));
    }
    LoadFunctionsIfNeeded();
  }
  void* GetProcAddress(const char* name) const override {
    return reinterpret_cast<void*>(Library().get_proc(name));
  }

 private:
  EGLDisplay display_;
  EGLContext context_;
};

}  // namespace

std::unique_ptr<Context> CreateEglContext(const ContextOptions& options) {
  const EglLibrary& lib = Library();
  if (!lib.error.empty()) throw UserError("EGL backend", lib.error);
  EGLDisplay display = EGL_NO_DISPLAY;
  if (lib.get_platform_display) {
    display = lib.get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  }
  EGLint major = 0, minor = 0;
  if (display == EGL_NO_DISPLAY || !lib.initialize(display, &major, &minor)) {
    display = lib.get_display(EGL_DEFAULT_DISPLAY);
    if (display == EGL_NO_DISPLAY || !lib.initialize(display, &major, &minor)) {
      throw UserError("EGL backend", "cannot initialise an EGL display (surfaceless or default)",
                      fmt::format("0x{:x}", lib.get_error()), "a Mesa or vendor EGL driver");
    }
  }
  const EGLint config_attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
  EGLConfig config = nullptr;
  EGLint num_configs = 0;
  const bool have_config = lib.choose_config(display, config_attribs, &config, 1, &num_configs) && num_configs > 0;
  if (!lib.bind_api(EGL_OPENGL_API)) {
    throw UserError("EGL backend", "eglBindAPI(EGL_OPENGL_API) failed", "", "desktop OpenGL support");
  }
  const EGLint context_attribs[] = {EGL_CONTEXT_MAJOR_VERSION, options.gl_major,
                                    EGL_CONTEXT_MINOR_VERSION, options.gl_minor,
                                    EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                    EGL_NONE};
  EGLContext context = lib.create_context(display, have_config ? config : nullptr, EGL_NO_CONTEXT, context_attribs);
  if (context == EGL_NO_CONTEXT) {
    throw UserError("EGL backend", "cannot create a core-profile OpenGL context",
                    fmt::format("0x{:x}", lib.get_error()), "OpenGL >= 3.3 core");
  }
  auto result = std::make_unique<EglContext>(display, context);
  result->MakeCurrent();
  return result;
}

}  // namespace plantnerf::render::internal
