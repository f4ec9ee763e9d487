# ui/: Dear ImGui panels (pure functions of AppState& and UiOptions&), the viewer state, and the
# frame renderer (panels + view texture into a GLFW window or an offscreen FBO).
#
# Dear ImGui comes from Debian (libimgui-dev: pkg-config `imgui`, static libimgui.a). Its prebuilt
# OpenGL3 backend cannot load GL under OSMesa, so the backends are compiled here from
# /usr/share/doc/libimgui-dev/examples/backends with IMGUI_IMPL_OPENGL_LOADER_CUSTOM and
# render/gl_api.h force-included: every GL call goes through the project's loader and nothing
# links libGL/libOpenGL. Our objects define the backend symbols, so the archive's
# copies are never pulled in.
find_package(PkgConfig REQUIRED)
pkg_check_modules(IMGUI IMPORTED_TARGET imgui)
pkg_check_modules(GLFW3 IMPORTED_TARGET glfw3)
if(NOT IMGUI_FOUND OR NOT TARGET plantnerf_render OR NOT GLFW3_FOUND)
  message(STATUS "ui: imgui, glfw3 or plantnerf_render missing; the viewer is not built")
  return()
endif()
set(PLANTNERF_IMGUI_BACKENDS /usr/share/doc/libimgui-dev/examples/backends)

add_library(plantnerf_imgui_backends STATIC
  ${PLANTNERF_IMGUI_BACKENDS}/imgui_impl_opengl3.cpp
  ${PLANTNERF_IMGUI_BACKENDS}/imgui_impl_glfw.cpp)
target_include_directories(plantnerf_imgui_backends PUBLIC /usr/include/imgui/backends
  PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(plantnerf_imgui_backends PRIVATE IMGUI_IMPL_OPENGL_LOADER_CUSTOM)
set_source_files_properties(${PLANTNERF_IMGUI_BACKENDS}/imgui_impl_opengl3.cpp PROPERTIES
  COMPILE_OPTIONS "-include;render/gl_api.h;-w")
set_source_files_properties(${PLANTNERF_IMGUI_BACKENDS}/imgui_impl_glfw.cpp PROPERTIES
  COMPILE_OPTIONS "-w")
target_link_libraries(plantnerf_imgui_backends PUBLIC PkgConfig::IMGUI PkgConfig::GLFW3)

plantnerf_add_library(NAME plantnerf_ui
  SRCS app_state.cc exports.cc live_training.cc panels.cc preview.cc preview_worker.cc project_training.cc scene_data.cc scene_panels.cc
       stage_runner.cc timed_frames.cc ui_renderer.cc view_image.cc
  DEPS plantnerf_render plantnerf_pipeline plantnerf_project plantnerf_train plantnerf_conformal plantnerf_io plantnerf_util
       plantnerf_imgui_backends)
