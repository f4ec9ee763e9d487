# plantnerf_conformal: pure maths of split-conformal calibration (scores, calibration store,
# quantile, intervals, plant-level risk control, baselines, coverage/ECE/AUSE/NLL). Depends on
# util alone: arrays in, numbers out. Sources are globbed.
file(GLOB PLANTNERF_CONFORMAL_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
plantnerf_add_library(NAME plantnerf_conformal
  SRCS ${PLANTNERF_CONFORMAL_SRCS}
  DEPS plantnerf_util Eigen3::Eigen)
