// GLFW window backend (linked; GLFW itself loads libGL/libEGL at run time).
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <fmt/format.h>

#include <cstdlib>
#include <mutex>

#include "core/util/check.h"
#include "render/context_backends.h"

namespace plantnerf::render::internal {
namespace {

std::string g_glfw_error;

class GlfwContext final : public Context {
 public:
  explicit GlfwContext(GLFWwindow* window) : window_(window) {}
  ~GlfwContext() override {
    ForgetLoadedContext(this);
    glfwDestroyWindow(window_);
  }
  Backend backend() const override { return Backend::kGlfw; }
  void MakeCurrent() override {
    glfwMakeContextCurrent(window_);
    LoadFunctionsIfNeeded();
  }
  void* GetProcAddress(const char* name) const override {
    return reinterpret_cast<void*>(glfwGetProcAddress(name));
  }
  void SwapBuffers() override { glfwSwapBuffers(window_); }
  GLFWwindow* glfw_window() const override { return window_; }

 private:
  GLFWwindow* window_;
};

}  // namespace

std::unique_ptr<Context> CreateGlfwContext(const ContextOptions& options) {
  static std::once_flag once;
  static bool initialised = false;
  std::call_once(once, [] {
    glfwSetErrorCallback([](int code, const char* message) {
      g_glfw_error = fmt::format("{} (0x{:x})", message ? message : "", code);
    });
    initialised = glfwInit() == GLFW_TRUE;
  });
  if (!initialised) {
    const char* display = std::getenv("DISPLAY");
    throw UserError("GLFW backend", "glfwInit failed: no display for a window",
                    fmt::format("DISPLAY={} {}", display ? display : "(unset)", g_glfw_error),
                    "an X11/Wayland session, or run under xvfb-run; headless work can use --gl osmesa or egl");
  }
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, options.gl_major);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, options.gl_minor);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_VISIBLE, options.visible ? GLFW_TRUE : GLFW_FALSE);
  GLFWwindow* window = glfwCreateWindow(options.width, options.height, options.title.c_str(), nullptr, nullptr);
  if (!window) {
    throw UserError("GLFW backend", "cannot create an OpenGL window", g_glfw_error, "OpenGL >= 3.3 core");
  }
  auto result = std::make_unique<GlfwContext>(window);
  result->MakeCurrent();
  return result;
}

}  // namespace plantnerf::render::internal
