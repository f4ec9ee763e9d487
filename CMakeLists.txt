cmake_minimum_required(VERSION 3.25)
project(UAPlantNeRF VERSION 0.1.0 LANGUAGES C CXX)

# ---- Options ---------------------------------------------------------------------------------
option(PLANTNERF_BUILD_GUI "Build the viewer (GLFW + Dear ImGui) and the render/ui libraries" ON)
option(PLANTNERF_BUILD_TESTS "Build the GoogleTest suite" ON)
option(PLANTNERF_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(PLANTNERF_PORTABLE "Portable build: no -march=native (binaries run on any x86-64)" OFF)
option(PLANTNERF_ASAN "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(PLANTNERF_FUZZ "Build the libFuzzer targets in tests/fuzz (needs clang; instruments every library with -fsanitize=fuzzer-no-link)" OFF)
set(PLANTNERF_CUDA AUTO CACHE STRING
    "CUDA backend of the hash-grid field: AUTO (on when a CUDA compiler and an NVIDIA driver are found), ON, OFF")
set_property(CACHE PLANTNERF_CUDA PROPERTY STRINGS AUTO ON OFF)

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
include(PlantNerfCuda)

# Release: -O3, native ISA unless portable. Floating-point stays IEEE (no -ffast-math): the
# trainer must be deterministic and the gradient checks must mean something.
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
# Host-compiler flags only (nvcc takes its own; see cmake/PlantNerfCuda.cmake).
if(NOT PLANTNERF_PORTABLE)
  add_compile_options($<$<AND:$<CONFIG:Release,RelWithDebInfo>,$<COMPILE_LANGUAGE:C,CXX>>:-march=native>)
endif()
add_compile_options($<$<COMPILE_LANGUAGE:C,CXX>:-Wall> $<$<COMPILE_LANGUAGE:C,CXX>:-Wextra>
                    $<$<COMPILE_LANGUAGE:C,CXX>:-Wno-unused-parameter>)
if(PLANTNERF_ASAN)
  # Any UB finding fails the run (a test or a fuzz target), instead of printing and going on.
  add_compile_options($<$<COMPILE_LANGUAGE:C,CXX>:-fsanitize=address,undefined>
                      $<$<COMPILE_LANGUAGE:C,CXX>:-fno-sanitize-recover=undefined>
                      $<$<COMPILE_LANGUAGE:C,CXX>:-fno-omit-frame-pointer>)
  add_link_options(-fsanitize=address,undefined)
endif()
if(PLANTNERF_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang" OR NOT CMAKE_C_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PLANTNERF_FUZZ=ON needs clang (libFuzzer), but the compilers are "
      "${CMAKE_C_COMPILER_ID} / ${CMAKE_CXX_COMPILER_ID}. Configure a fresh build folder with "
      "-DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ (Debian packages clang and "
      "libclang-rt-14-dev; scripts/setup-deps installs them), or use scripts/fuzz.")
  endif()
  # Coverage instrumentation for libFuzzer in every library; the fuzz targets link
  # -fsanitize=fuzzer (tests/fuzz). Without PLANTNERF_ASAN the sanitizer coverage callbacks
  # come from the fuzzer runtime alone, so ordinary executables need ASan/UBSan to link.
  if(NOT PLANTNERF_ASAN)
    message(FATAL_ERROR "PLANTNERF_FUZZ=ON needs PLANTNERF_ASAN=ON (the instrumented libraries "
      "need a sanitizer runtime, and fuzzing without ASan misses memory errors)")
  endif()
  add_compile_options($<$<COMPILE_LANGUAGE:C,CXX>:-fsanitize=fuzzer-no-link>)
endif()

# Paths the code may use at run time to find resources (presets, shaders, colormaps).
set(PLANTNERF_RESOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/resources)
set(PLANTNERF_SHARED_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../shared/data)

include_directories(${CMAKE_CURRENT_SOURCE_DIR})

# Core modules, in dependency order (each may depend only on modules before it).
set(PLANTNERF_CORE_MODULES
  util geometry io conformal field
  volume synth frames masks
  model mesh project
  train uncertainty guidance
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
elseif(PLANTNERF_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(PLANTNERF_BUILD_BENCH)
  add_subdirectory(bench)
endif()
