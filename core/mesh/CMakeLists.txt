# plantnerf_mesh: marching cubes, mesh topology (components, watertightness), convex hull, traits,
# uncertainty-filtered extraction from a trained field, glb / PLY exports.
file(GLOB PLANTNERF_MESH_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
plantnerf_add_library(NAME plantnerf_mesh
  SRCS ${PLANTNERF_MESH_SRCS}
  DEPS plantnerf_io plantnerf_field plantnerf_volume plantnerf_geometry plantnerf_util Eigen3::Eigen)
