# plantnerf_field: encodings (frequency, hash grid, SH), MLP with dropout, the dual-head field,
# the occupancy grid.
plantnerf_add_library(NAME plantnerf_field
  SRCS
    dual_head_field.cc
    dual_head_field_config.cc
    dual_head_multipass.cc
    encoding.cc
    huge_pages.cc
    mlp.cc
    mlp_kernels.cc
    occupancy_grid.cc
  DEPS plantnerf_util Eigen3::Eigen)
