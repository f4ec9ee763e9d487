# plantnerf_guidance: re-capture guidance (direction bins, virtual views, ranking, polar map PNG)
# and the per-region uncertainty decomposition (paper §6.4 / Table 11).
file(GLOB PLANTNERF_GUIDANCE_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
plantnerf_add_library(NAME plantnerf_guidance
  SRCS ${PLANTNERF_GUIDANCE_SRCS}
  DEPS plantnerf_model plantnerf_io plantnerf_geometry plantnerf_util Eigen3::Eigen ${OpenCV_LIBS})
