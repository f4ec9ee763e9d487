# One ctest per *_test.cc file, named frames/<stem without _test>. Files whose stem is listed in
# PLANTNERF_FRAMES_SLOW_TESTS get the `slow` label.
file(GLOB PLANTNERF_FRAMES_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(src ${PLANTNERF_FRAMES_TESTS})
  get_filename_component(stem ${src} NAME_WE)
  string(REGEX REPLACE "_test$" "" name ${stem})
  plantnerf_add_test(MODULE frames NAME ${name} SRCS ${src} DEPS plantnerf_frames)
endforeach()
