# render/: OpenGL context backends (OSMesa and EGL through dlopen, GLFW window), the project's GL
# loader (gl_api.h), the offscreen mesh rasteriser and the synth-plant renderer.
#
# Nothing here links libGL/libOpenGL/libOSMesa/libEGL: GL entry points come from the context's
# GetProcAddress, so one binary runs with any backend and a missing backend is a clear error.
find_package(PkgConfig REQUIRED)
pkg_check_modules(GLFW3 IMPORTED_TARGET glfw3)

# Embed resources/shaders/*.{vert,frag} as string constants (no run-time file lookup).
set(PLANTNERF_SHADER_DIR ${PROJECT_SOURCE_DIR}/resources/shaders)
set(PLANTNERF_SHADERS mesh.vert mesh_color.frag mesh_aux.frag)
set(_shader_header ${CMAKE_CURRENT_BINARY_DIR}/generated/render/shaders_embedded.h)
set(_shader_text "// Generated from resources/shaders by render/CMakeLists.txt. Do not edit.\n#pragma once\nnamespace plantnerf::render::shaders {\n")
foreach(_shader ${PLANTNERF_SHADERS})
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PLANTNERF_SHADER_DIR}/${_shader})
  file(READ ${PLANTNERF_SHADER_DIR}/${_shader} _source)
  string(REGEX REPLACE "[._]" ";" _parts ${_shader})
  set(_name "k")
  foreach(_p ${_parts})
    string(SUBSTRING ${_p} 0 1 _first)
    string(TOUPPER ${_first} _first)
    string(SUBSTRING ${_p} 1 -1 _rest)
    string(APPEND _name ${_first}${_rest})
  endforeach()
  string(APPEND _shader_text "inline constexpr const char* ${_name} = R\"glsl(${_source})glsl\";\n")
endforeach()
string(APPEND _shader_text "}  // namespace plantnerf::render::shaders\n")
file(WRITE ${_shader_header}.tmp "${_shader_text}")
file(COPY_FILE ${_shader_header}.tmp ${_shader_header} ONLY_IF_DIFFERENT)

set(PLANTNERF_RENDER_SRCS
  context.cc
  egl_context.cc
  gl_api.cc
  gl_program.cc
  osmesa_context.cc
  rasterizer.cc
  scene_renderer.cc)
set(PLANTNERF_RENDER_DEPS plantnerf_util plantnerf_geometry ${CMAKE_DL_LIBS})
if(GLFW3_FOUND)
  list(APPEND PLANTNERF_RENDER_SRCS glfw_context.cc)
  list(APPEND PLANTNERF_RENDER_DEPS PkgConfig::GLFW3)
else()
  list(APPEND PLANTNERF_RENDER_SRCS glfw_missing.cc)
endif()
if(TARGET plantnerf_synth)
  list(APPEND PLANTNERF_RENDER_SRCS synth_render.cc)
  list(APPEND PLANTNERF_RENDER_DEPS plantnerf_synth ${OpenCV_LIBS})
  if(TARGET plantnerf_io)
    list(APPEND PLANTNERF_RENDER_SRCS synth_job.cc)
    list(APPEND PLANTNERF_RENDER_DEPS plantnerf_io)
  endif()
endif()
plantnerf_add_library(NAME plantnerf_render
  SRCS ${PLANTNERF_RENDER_SRCS}
  DEPS ${PLANTNERF_RENDER_DEPS})
target_include_directories(plantnerf_render PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
