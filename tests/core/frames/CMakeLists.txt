# One ctest per *_test.cc file, named frames/<stem without _test>. The COLMAP runner tests live
# here until tests/core/io globs its own files (they belong to core/io/colmap_runner).
# colmap_romi runs COLMAP on 20 real photos (~1 min on 2 cores): label slow.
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
