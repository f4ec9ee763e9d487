# plantnerf_io: images, datasets (transforms.json, COLMAP models, ROMI scans), meshes, the COLMAP
# runner. Sources are globbed so other engineers can add files here without touching this list.
file(GLOB PLANTNERF_IO_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
plantnerf_add_library(NAME plantnerf_io
  SRCS ${PLANTNERF_IO_SRCS}
  DEPS plantnerf_geometry plantnerf_util ${OpenCV_LIBS})
