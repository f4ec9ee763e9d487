# plantnerf_geometry: camera models, rigid/similarity transforms, rays, boxes. Sources are globbed
# so other engineers can add files here without touching this list.
file(GLOB PLANTNERF_GEOMETRY_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
plantnerf_add_library(NAME plantnerf_geometry
  SRCS ${PLANTNERF_GEOMETRY_SRCS}
  DEPS plantnerf_util Eigen3::Eigen)
