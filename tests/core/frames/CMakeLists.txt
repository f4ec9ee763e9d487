# One ctest per *_test.cc file, named frames/<stem without _test>. colmap_romi (the real-data
# acceptance run of core/io/colmap_runner: COLMAP on 20 ROMI photos, ~30-60 s on 2 cores) lives
# here so that it can carry the `slow` label; the fast runner tests are tests/core/io.
file(GLOB PLANTNERF_FRAMES_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(src ${PLANTNERF_FRAMES_TESTS})
  get_filename_component(stem ${src} NAME_WE)
  string(REGEX REPLACE "_test$" "" name ${stem})
  if(name STREQUAL "colmap_romi")
    plantnerf_add_test(MODULE frames NAME ${name} SRCS ${src}
                       DEPS plantnerf_frames plantnerf_io LABELS slow TIMEOUT 900)
  else()
    plantnerf_add_test(MODULE frames NAME ${name} SRCS ${src} DEPS plantnerf_frames plantnerf_io)
  endif()
endforeach()
