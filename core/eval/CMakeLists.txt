# plantnerf_eval: evaluation metrics (PSNR, SSIM, Chamfer / F-score, bootstrap intervals, Wilcoxon
# signed-rank). The metric sources depend on util alone; the KD-tree is
# Debian's header-only nanoflann. Protocols and the report may add sources here; they
# are globbed. The report writer (html_writer.cc) encodes images with OpenCV; the protocol reads
# residual files and calibrates through plantnerf_conformal; SSIM inputs are loaded by plantnerf_io;
# region names (Table 11) come from plantnerf_synth.
file(GLOB PLANTNERF_EVAL_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
plantnerf_add_library(NAME plantnerf_eval
  SRCS ${PLANTNERF_EVAL_SRCS}
  DEPS plantnerf_project plantnerf_conformal plantnerf_synth plantnerf_io plantnerf_util Eigen3::Eigen ${OpenCV_LIBS})
