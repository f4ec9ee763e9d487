# plantnerf_model: a trained model for inference — checkpoints, the model view and sampling
# options, the ray renderer, the views of the dataset a model was trained on, and model loading.
# Training (core/train), uncertainty, mesh, guidance, the pipeline and the viewer build on it.
# Depends on field, volume, io and geometry.
file(GLOB PLANTNERF_MODEL_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
plantnerf_add_library(NAME plantnerf_model
  SRCS ${PLANTNERF_MODEL_SRCS}
  DEPS plantnerf_field plantnerf_volume plantnerf_io plantnerf_geometry plantnerf_util Eigen3::Eigen)
