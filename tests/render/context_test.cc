#include "render/context.h"

#include <gtest/gtest.h>

#include <cstdlib>

#include "core/util/check.h"
#include "render/gl_api.h"
#include "tests/render/render_testing.h"

namespace plantnerf::render {
namespace {

TEST(ContextOptions, DefaultsAreValid) {
  std::string error;
  EXPECT_TRUE(ContextOptions().IsValid(&error)) << error;
  ContextOptions old;
  old.gl_major = 2;
  EXPECT_FALSE(old.IsValid(&error));
  EXPECT_THROW(CreateContext(old), UserError);
}

TEST(Backend, NamesRoundTrip) {
  for (Backend b : {Backend::kAuto, Backend::kOsMesa, Backend::kEgl, Backend::kGlfw}) {
    EXPECT_EQ(BackendFromName(BackendName(b)), b);
  }
  EXPECT_FALSE(BackendFromName("vulkan").has_value());
}

TEST(Context, OsMesaGivesACoreProfileContext) {
  ContextOptions o;
  o.backend = Backend::kOsMesa;
  auto context = CreateContext(o);
  ASSERT_NE(context, nullptr);
  EXPECT_EQ(context->backend(), Backend::kOsMesa);
  const std::string d = context->Description();
  EXPECT_NE(d.find("Core Profile"), std::string::npos) << d;
  GLint major = 0, minor = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &major);
  glGetIntegerv(GL_MINOR_VERSION, &minor);
  EXPECT_GE(major * 10 + minor, 33);
}

TEST(Context, EglSurfacelessWhenAvailable) {
  PLANTNERF_CONTEXT_OR_SKIP(context, Backend::kEgl);
  EXPECT_EQ(context->backend(), Backend::kEgl);
  EXPECT_FALSE(context->Description().empty());
}

TEST(Context, TwoBackendsInOneProcess) {
  ContextOptions o;
  o.backend = Backend::kOsMesa;
  auto a = CreateContext(o);
  std::string why;
  if (!IsBackendAvailable(Backend::kEgl, &why)) GTEST_SKIP() << why;
  o.backend = Backend::kEgl;
  auto b = CreateContext(o);
  a->MakeCurrent();
  glClearColor(0, 0, 0, 1);
  EXPECT_EQ(glGetError(), static_cast<GLenum>(GL_NO_ERROR));
  b->MakeCurrent();
  glClearColor(0, 0, 0, 1);
  EXPECT_EQ(glGetError(), static_cast<GLenum>(GL_NO_ERROR));
}

TEST(Context, BadBackendFromEnvironmentIsAClearError) {
  setenv("PLANTNERF_GL_BACKEND", "vulkan", 1);
  try {
    CreateContext();
    ADD_FAILURE() << "no error";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("vulkan"), std::string::npos) << e.what();
  }
  unsetenv("PLANTNERF_GL_BACKEND");
}

TEST(Context, GlfwWithoutDisplayIsAClearError) {
  if (std::getenv("DISPLAY") || std::getenv("WAYLAND_DISPLAY")) GTEST_SKIP() << "a display is present";
  ContextOptions o;
  o.backend = Backend::kGlfw;
  try {
    CreateContext(o);
    ADD_FAILURE() << "no error";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("xvfb-run"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace plantnerf::render
