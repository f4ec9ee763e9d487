cmake_minimum_required(VERSION 3.25)
project(UAPlantNeRF VERSION 0.1.0 LANGUAGES C CXX)

# ---- Options ---------------------------------------------------------------------------------
option(PLANTNERF_BUILD_GUI "Build the viewer (GLFW + Dear ImGui) and the render/ui libraries" ON)
option(PLANTNERF_BUILD_TESTS "Build the GoogleTest suite" ON)
option(PLANTNERF_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(PLANTNERF_PORTABLE "Portable build: no -march=native (binaries run on any x86-64)" OFF)
option(PLANTNERF_ASAN "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(PlantNerfHelpers)
include(PlantNerfDependencies)

# Release: -O3, native ISA unless portable. Floating-point stays IEEE (no -ffast-math): the
# trainer must be deterministic and the gradient checks must mean something.
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
if(NOT PLANTNERF_PORTABLE)
  add_compile_options($<$<CONFIG:Release,RelWithDebInfo>:-march=native>)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)
if(PLANTNERF_ASAN)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Paths the code may use at run time to find resources (presets, shaders, colormaps).
set(PLANTNERF_RESOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/resources)
set(PLANTNERF_SHARED_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../shared/data)

include_directories(${CMAKE_CURRENT_SOURCE_DIR})

# Core modules, in dependency order (each may depend only on modules before it).
set(PLANTNERF_CORE_MODULES
  util geometry io conformal field
  volume synth frames
  train uncertainty
  mesh guidance
  eval pipeline)
set(PLANTNERF_BIN_DIR ${PROJECT_BINARY_DIR}/bin)

add_subdirectory(core)
if(PLANTNERF_BUILD_GUI)
  add_subdirectory(render)
  add_subdirectory(ui)
endif()
add_subdirectory(app)

# `cmake --install build --prefix P`: P/bin/plantnerf (and plantnerf-viewer), P/share/plantnerf/
# presets and shaders. The binaries find the presets relative to themselves (core/util/
# install_paths.h), so the prefix can be anywhere and moved; shaders and colormaps are also
# compiled in.
install(TARGETS plantnerf RUNTIME DESTINATION bin)
if(TARGET plantnerf-viewer)
  install(TARGETS plantnerf-viewer RUNTIME DESTINATION bin)
endif()
install(DIRECTORY resources/presets resources/shaders DESTINATION share/plantnerf)

if(PLANTNERF_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PLANTNERF_BUILD_BENCH)
  add_subdirectory(bench)
endif()
