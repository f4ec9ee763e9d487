#include "render/context.h"

#include <fmt/format.h>

#include <cstdlib>

#include "render/context_backends.h"
#include "render/gl_api.h"
#include "core/util/check.h"

namespace plantnerf::render {
namespace {
const Context* g_loaded_for = nullptr;
}

std::string BackendName(Backend backend) {
  switch (backend) {
    case Backend::kAuto: return "auto";
    case Backend::kOsMesa: return "osmesa";
    case Backend::kEgl: return "egl";
    case Backend::kGlfw: return "glfw";
  }
  return "auto";
}

std::optional<Backend> BackendFromName(const std::string& name) {
  for (Backend b : {Backend::kAuto, Backend::kOsMesa, Backend::kEgl, Backend::kGlfw}) {
    if (BackendName(b) == name) return b;
  }
  return std::nullopt;
}

bool ContextOptions::IsValid(std::string* error) const {
  if (gl_major < 3 || (gl_major == 3 && gl_minor < 3)) {
    if (error) *error = fmt::format("OpenGL version must be >= 3.3 (got {}.{})", gl_major, gl_minor);
    return false;
  }
  if (width <= 0 || height <= 0) {
    if (error) *error = fmt::format("window size must be positive (got {}x{})", width, height);
    return false;
  }
  return true;
}

void Context::LoadFunctionsIfNeeded() {
  if (g_loaded_for == this && GlFunctionsLoaded()) return;
  std::string missing;
  const Context* self = this;
  // A captureless trampoline: GetProcAddress is virtual, so go through a static pointer.
  static thread_local const Context* current = nullptr;
  current = self;
  const bool ok = LoadGlFunctions([](const char* name) { return current->GetProcAddress(name); }, &missing);
  if (!ok) {
    g_loaded_for = nullptr;
    throw UserError(BackendName(backend()) + " OpenGL context", "missing OpenGL entry points", missing,
                    "an OpenGL 3.3 core-profile driver");
  }
  g_loaded_for = this;
}

std::string Context::Description() {
  MakeCurrent();
  const auto* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  const auto* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  return fmt::format("{} / {}", renderer ? renderer : "?", version ? version : "?");
}

std::unique_ptr<Context> CreateContext(const ContextOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("render context options", error);
  Backend backend = options.backend;
  if (backend == Backend::kAuto) {
    if (const char* env = std::getenv("PLANTNERF_GL_BACKEND"); env && *env) {
      const auto b = BackendFromName(env);
      if (!b || *b == Backend::kAuto) {
        throw UserError("$PLANTNERF_GL_BACKEND", "unknown OpenGL backend", env, "osmesa, egl or glfw");
      }
      backend = *b;
    }
  }
  ContextOptions resolved = options;
  if (backend == Backend::kAuto) {
    std::string why_osmesa, why_egl;
    try {
      resolved.backend = Backend::kOsMesa;
      return internal::CreateOsMesaContext(resolved);
    } catch (const UserError& e) {
      why_osmesa = e.what();
    }
    try {
      resolved.backend = Backend::kEgl;
      return internal::CreateEglContext(resolved);
    } catch (const UserError& e) {
      why_egl = e.what();
    }
    throw UserError("OpenGL", "no headless OpenGL backend works here",
                    fmt::format("OSMesa: {}; EGL: {}", why_osmesa, why_egl),
                    "libosmesa6 or libegl-mesa0 (scripts/setup-deps installs both)");
  }
  resolved.backend = backend;
  switch (backend) {
    case Backend::kOsMesa: return internal::CreateOsMesaContext(resolved);
    case Backend::kEgl: return internal::CreateEglContext(resolved);
    case Backend::kGlfw: return internal::CreateGlfwContext(resolved);
    case Backend::kAuto: break;
  }
  throw InvariantError("unreachable backend");
}

bool IsBackendAvailable(Backend backend, std::string* why) {
  try {
    ContextOptions o;
    o.backend = backend;
    auto context = CreateContext(o);
    return context != nullptr;
  } catch (const std::exception& e) {
    if (why) *why = e.what();
    return false;
  }
}

namespace internal {
void ForgetLoadedContext(const Context* context) {
  if (g_loaded_for == context) g_loaded_for = nullptr;
}
}  // namespace internal

}  // namespace plantnerf::render
