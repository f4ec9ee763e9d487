# plantnerf_field: encodings (frequency, hash grid, SH), MLP with dropout, the dual-head field,
# the occupancy grid, the device seam (field_backend) and, with PLANTNERF_CUDA, the CUDA field.
plantnerf_add_library(NAME plantnerf_field
  SRCS
    dual_head_field.cc
    dual_head_field_config.cc
    dual_head_multipass.cc
    cuda/field_params.cc
    encoding.cc
    field_backend.cc
    field_reference.cc
    huge_pages.cc
    mlp.cc
    mlp_kernels.cc
    occupancy_grid.cc
  DEPS plantnerf_util Eigen3::Eigen)
if(PLANTNERF_WITH_CUDA)
  add_subdirectory(cuda)
endif()
