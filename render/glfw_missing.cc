// Built when GLFW was not found at configure time: the window backend reports that clearly.
#include "core/util/check.h"
#include "render/context_backends.h"

namespace plantnerf::render::internal {

std::unique_ptr<Context> CreateGlfwContext(const ContextOptions&) {
  throw UserError("GLFW backend", "this build has no GLFW support", "",
                  "rebuild with libglfw3-dev installed, or use --gl osmesa / egl");
}

}  // namespace plantnerf::render::internal
