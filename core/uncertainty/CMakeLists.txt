# plantnerf_uncertainty: K-pass MC-Dropout inference (shared-encoding fast path), per-view
# uncertainty maps (float TIFFs, heatmaps) and the per-plant residual file for calibration.
# Depends on model (checkpoint, renderer, views), field, volume, io and conformal (residual file).
file(GLOB PLANTNERF_UNCERTAINTY_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
plantnerf_add_library(NAME plantnerf_uncertainty
  SRCS ${PLANTNERF_UNCERTAINTY_SRCS}
  DEPS plantnerf_model plantnerf_project plantnerf_conformal plantnerf_field plantnerf_volume plantnerf_io
       plantnerf_util Eigen3::Eigen)
