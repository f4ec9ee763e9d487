# plantnerf_volume: ray sampling (clipping, stratified, occupancy-guided marching, hierarchical),
# compositing forward/backward, the distortion loss.
plantnerf_add_library(NAME plantnerf_volume
  SRCS
    compositing.cc
    sampling.cc
  DEPS plantnerf_field plantnerf_util Eigen3::Eigen)
