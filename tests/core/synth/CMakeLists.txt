plantnerf_add_test(MODULE synth NAME plant SRCS plant_test.cc DEPS plantnerf_synth)
plantnerf_add_test(MODULE synth NAME trajectory SRCS trajectory_test.cc DEPS plantnerf_synth)
plantnerf_add_test(MODULE synth NAME bvh_regions SRCS bvh_regions_test.cc DEPS plantnerf_synth)
# Temporary home of the mesh I/O test until tests/core/io/ globs *_test.cc.
if(NOT EXISTS ${PROJECT_SOURCE_DIR}/tests/core/io/CMakeLists.txt)
  plantnerf_add_test(MODULE synth NAME mesh_io SRCS ${PROJECT_SOURCE_DIR}/tests/core/io/mesh_io_test.cc
                     DEPS plantnerf_synth)
endif()
