# plantnerf_masks: one plant mask per frame — the masks a dataset gives (masks/ folder, image
# alpha, nerfstudio mask_path, ROMI mask filesets) checked against their images, automatic
# segmentation (colour index + Otsu, border-colour background model) for the rest, and the
# masks/ folder with masks.json. Depends on io (datasets, mask files) and OpenCV.
file(GLOB PLANTNERF_MASKS_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
plantnerf_add_library(NAME plantnerf_masks
  SRCS ${PLANTNERF_MASKS_SRCS}
  DEPS plantnerf_io plantnerf_util ${OpenCV_LIBS})
