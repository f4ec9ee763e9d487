// Helpers shared by the render tests: which backends to run on.
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "render/context.h"

namespace plantnerf::render::testing {

// The headless backends the render tests run on. OSMesa is a project dependency and must work;
// EGL runs when this machine has a working EGL driver (the test says so when it has not).
inline std::unique_ptr<Context> MakeContextOrSkip(Backend backend) {
  std::string why;
  if (backend == Backend::kEgl && !IsBackendAvailable(backend, &why)) {
    return nullptr;
  }
  ContextOptions o;
  o.backend = backend;
  return CreateContext(o);
}

}  // namespace plantnerf::render::testing

#define PLANTNERF_CONTEXT_OR_SKIP(var, backend)                                          \
  auto var = ::plantnerf::render::testing::MakeContextOrSkip(backend);                  \
  if (!var) GTEST_SKIP() << "backend " << ::plantnerf::render::BackendName(backend)     \
                         << " is not available on this machine"
