# VISAR frame selection: decode a video or an image folder, score every frame (sharpness, motion,
# coverage), suppress near neighbours in time, keep the top N, write them with selection.json.
plantnerf_add_library(NAME plantnerf_frames
  SRCS
    frame_source.cc
    frame_scores.cc
    frame_selection.cc
    select_frames.cc
  DEPS plantnerf_util ${OpenCV_LIBS})
