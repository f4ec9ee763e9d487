# plantnerf_train: losses, Adam (dense + lazy/sparse), LR schedule, presets, the training step,
# the Trainer controller and view metrics. Depends on model (checkpoints, renderer, training
# data), field, volume, io, geometry.
file(GLOB PLANTNERF_TRAIN_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
set(plantnerf_train_deps plantnerf_util)
foreach(dep geometry io field volume model)
  if(TARGET plantnerf_${dep})
    list(APPEND plantnerf_train_deps plantnerf_${dep})
  endif()
endforeach()
plantnerf_add_library(NAME plantnerf_train
  SRCS ${PLANTNERF_TRAIN_SRCS}
  DEPS ${plantnerf_train_deps} Eigen3::Eigen)
# The source tree's resources (presets) are compiled into this library only, so no other
# object file depends on where the checkout lives (ccache hits across checkouts).
target_compile_definitions(plantnerf_train PRIVATE
  PLANTNERF_RESOURCE_DIR="${PLANTNERF_RESOURCE_DIR}")
