# plantnerf_pipeline: one plant end to end (select → pose → train → uncertainty → calibration →
# mesh → guidance → report), resumable through project.json, and a batch of plants.
# One source per stage (<stage>_stage.cc) plus the runner; they are globbed.
file(GLOB PLANTNERF_PIPELINE_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
if(PLANTNERF_PIPELINE_SRCS)
  plantnerf_add_library(NAME plantnerf_pipeline
    SRCS ${PLANTNERF_PIPELINE_SRCS}
    DEPS plantnerf_eval plantnerf_guidance plantnerf_mesh plantnerf_conformal plantnerf_uncertainty
         plantnerf_train plantnerf_project plantnerf_model plantnerf_masks plantnerf_frames plantnerf_synth plantnerf_io plantnerf_geometry
         plantnerf_util Eigen3::Eigen)
endif()
