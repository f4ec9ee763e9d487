# The optional CUDA backend of the hash-grid field (core/field/cuda, docs/cuda.md).
#
# PLANTNERF_CUDA=OFF: no CUDA anywhere (the build is the CPU-only one, flag for flag).
# PLANTNERF_CUDA=ON: a CUDA compiler is required (configure fails with a message otherwise); the
#   binaries still run, and every test passes, on a machine without a GPU (the CUDA tests skip).
# PLANTNERF_CUDA=AUTO (default): ON when CMake finds a CUDA compiler AND this machine has an
#   NVIDIA driver; otherwise OFF. A build machine with nvcc but no GPU (CI) stays CPU-only, so its
#   build time and outputs do not change.
#
# Architectures: sm_90 (H100 / H200) unless CMAKE_CUDA_ARCHITECTURES is given.
# Sets PLANTNERF_WITH_CUDA (TRUE/FALSE) for the rest of the build.

set(PLANTNERF_WITH_CUDA FALSE)
string(TOUPPER "${PLANTNERF_CUDA}" plantnerf_cuda_mode)
if(NOT plantnerf_cuda_mode MATCHES "^(AUTO|ON|OFF)$")
  message(FATAL_ERROR "PLANTNERF_CUDA is '${PLANTNERF_CUDA}'; expected AUTO, ON or OFF")
endif()

if(NOT plantnerf_cuda_mode STREQUAL "OFF")
  include(CheckLanguage)
  check_language(CUDA)
  set(plantnerf_driver_found FALSE)
  if(EXISTS "/proc/driver/nvidia/version")
    set(plantnerf_driver_found TRUE)
  endif()
  if(plantnerf_cuda_mode STREQUAL "ON")
    if(NOT CMAKE_CUDA_COMPILER)
      message(FATAL_ERROR
        "PLANTNERF_CUDA=ON but CMake found no CUDA compiler (nvcc). Install the CUDA toolkit and "
        "put nvcc on PATH, or set CUDACXX / CMAKE_CUDA_COMPILER, or configure with "
        "-DPLANTNERF_CUDA=OFF (or AUTO).")
    endif()
    set(PLANTNERF_WITH_CUDA TRUE)
  elseif(CMAKE_CUDA_COMPILER AND plantnerf_driver_found)
    set(PLANTNERF_WITH_CUDA TRUE)
  elseif(CMAKE_CUDA_COMPILER)
    message(STATUS "PLANTNERF_CUDA=AUTO: found ${CMAKE_CUDA_COMPILER} but no NVIDIA driver "
                   "(/proc/driver/nvidia/version); building without CUDA (-DPLANTNERF_CUDA=ON forces it)")
  endif()
endif()

if(PLANTNERF_WITH_CUDA)
  if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
    set(CMAKE_CUDA_ARCHITECTURES 90)
  endif()
  enable_language(CUDA)
  find_package(CUDAToolkit REQUIRED)
  set(CMAKE_CUDA_STANDARD 17)
  set(CMAKE_CUDA_STANDARD_REQUIRED ON)
  # IEEE float like the CPU path (no --use_fast_math): the comparison against the CPU must mean
  # something.
  set(CMAKE_CUDA_FLAGS_RELEASE "-O3 -DNDEBUG")
  message(STATUS "PLANTNERF_CUDA: CUDA backend ON (${CMAKE_CUDA_COMPILER}, CUDA "
                 "${CMAKE_CUDA_COMPILER_VERSION}, architectures ${CMAKE_CUDA_ARCHITECTURES})")
endif()
