# plantnerf_project: the plant project folder — one layout type for every path in it, typed
# readers and writers of its files (model config, maps index, ground-truth lookup), and the one
# loader that gives downstream stages, eval and the viewer a trained model with its dataset, up
# axis and units. Depends on model, mesh (up axis) and io.
file(GLOB PLANTNERF_PROJECT_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
plantnerf_add_library(NAME plantnerf_project
  SRCS ${PLANTNERF_PROJECT_SRCS}
  DEPS plantnerf_model plantnerf_mesh plantnerf_io plantnerf_geometry plantnerf_util Eigen3::Eigen)
