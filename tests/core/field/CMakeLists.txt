plantnerf_add_test(MODULE field NAME encoding_mlp SRCS encoding_mlp_test.cc DEPS plantnerf_field)
plantnerf_add_test(MODULE field NAME field SRCS field_test.cc DEPS plantnerf_field)
plantnerf_add_test(MODULE field NAME occupancy_grid SRCS occupancy_grid_test.cc DEPS plantnerf_field)
plantnerf_add_test(MODULE field NAME field_backend SRCS field_backend_test.cc DEPS plantnerf_field)
# The CUDA kernels' arithmetic (core/field/cuda/field_math.h) on the CPU: every build, no GPU.
plantnerf_add_test(MODULE field NAME cuda_math SRCS cuda_math_test.cc DEPS plantnerf_field)
if(PLANTNERF_WITH_CUDA)
  # CUDA against the CPU (skips, with the reason, on a machine without a usable GPU).
  plantnerf_add_test(MODULE field NAME cuda_field SRCS cuda_field_test.cc
                     DEPS plantnerf_field plantnerf_volume CUDA::cudart_static)
endif()
