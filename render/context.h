// OpenGL contexts behind one interface (after polyscope's glfw/egl/mock backends): OSMesa
// (software, core profile ≥ 3.3), EGL surfaceless (headless, any Mesa or vendor driver) and a
// GLFW window. The backend is chosen at run time; OSMesa and EGL are opened with dlopen, so a
// machine without them gets a clear UserError instead of a crash or a link failure.
//
// All drawing goes to framebuffer objects; the OSMesa and EGL contexts have no usable default
// framebuffer. GL entry points are loaded through the context (render/gl_api.h).
#pragma once

#include <memory>
#include <optional>
#include <string>

struct GLFWwindow;

namespace plantnerf::render {

// Which implementation of Context.
enum class Backend {
  kAuto,    // $PLANTNERF_GL_BACKEND if set, else the first that works of OSMesa, EGL
  kOsMesa,  // libOSMesa (Mesa llvmpipe), no display needed
  kEgl,     // EGL_PLATFORM_SURFACELESS_MESA (or the default display), no display needed
  kGlfw,    // a GLFW window (needs a display: X11/Wayland, or xvfb-run)
};

// "auto", "osmesa", "egl", "glfw".
std::string BackendName(Backend backend);
// Inverse of BackendName; nullopt for anything else.
std::optional<Backend> BackendFromName(const std::string& name);

// Options of CreateContext.
struct ContextOptions {
  Backend backend = Backend::kAuto;  // which implementation
  int gl_major = 3;                  // requested core-profile version (≥ 3.3)
  int gl_minor = 3;
  int width = 640;                   // GLFW window size in screen pixels (other backends: unused)
  int height = 480;
  bool visible = false;              // GLFW: show the window (false: hidden, for offscreen work)
  std::string title = "UA-PlantNeRF";  // GLFW window title

  // True when the version is ≥ 3.3 and the size positive; else writes why to *error.
  bool IsValid(std::string* error) const;
};

// A current-able OpenGL core-profile context.
class Context {
 public:
  virtual ~Context() = default;
  // Which backend this is (never kAuto).
  virtual Backend backend() const = 0;
  // Makes the context current on the calling thread and, when another context was current
  // before, reloads the GL function pointers from this one. Throws UserError on failure.
  virtual void MakeCurrent() = 0;
  // Looks up a GL entry point in this backend (nullptr when absent).
  virtual void* GetProcAddress(const char* name) const = 0;
  // GLFW: swaps the window's buffers. Other backends: no-op.
  virtual void SwapBuffers() {}
  // GLFW: the window; nullptr for offscreen backends.
  virtual GLFWwindow* glfw_window() const { return nullptr; }

  // GL_RENDERER and GL_VERSION of the current context, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)
  // / 4.5 (Core Profile) Mesa 22.3.6". Makes the context current.
  std::string Description();

 protected:
  // Loads GL function pointers for this context if it is not the last one loaded.
  void LoadFunctionsIfNeeded();
};

// Creates a context and makes it current. Throws UserError naming the backend and what is
// missing ("libOSMesa.so.8 not found: install libosmesa6", "no display for GLFW: run under
// xvfb-run", …) when it cannot be created.
std::unique_ptr<Context> CreateContext(const ContextOptions& options = {});

// True when a context of `backend` can be created here (tries it). Writes why not to *why.
bool IsBackendAvailable(Backend backend, std::string* why = nullptr);

}  // namespace plantnerf::render
