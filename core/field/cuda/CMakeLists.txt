# The CUDA backend of the hash-grid field (PLANTNERF_CUDA; cmake/PlantNerfCuda.cmake): compiled
# into plantnerf_field, so MakeField (core/field/field_backend.h) can place fields on the GPU.
# Two small .cu files (kernels only) keep nvcc's share of the build short; the host side is C++.
target_sources(plantnerf_field PRIVATE
  cuda_field.cc
  field_kernels.cu
  train_kernels.cu)
target_compile_definitions(plantnerf_field PRIVATE PLANTNERF_HAVE_CUDA=1)
target_link_libraries(plantnerf_field PRIVATE CUDA::cudart_static CUDA::cublas)
