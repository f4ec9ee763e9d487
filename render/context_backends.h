// Backend factories behind CreateContext (internal to render/).
#pragma once

#include <memory>

#include "render/context.h"

namespace plantnerf::render::internal {

// Each throws UserError with a clear message when the backend is unavailable.
std::unique_ptr<Context> CreateOsMesaContext(const ContextOptions& options);
std::unique_ptr<Context> CreateEglContext(const ContextOptions& options);
std::unique_ptr<Context> CreateGlfwContext(const ContextOptions& options);

// Called by a context's destructor so a later context at the same address reloads functions.
void ForgetLoadedContext(const Context* context);

}  // namespace plantnerf::render::internal
