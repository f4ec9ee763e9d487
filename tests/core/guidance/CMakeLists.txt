# One ctest per *_test.cc file, named guidance/<stem without _test>.
file(GLOB PLANTNERF_GUIDANCE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(src ${PLANTNERF_GUIDANCE_TESTS})
  get_filename_component(stem ${src} NAME_WE)
  string(REGEX REPLACE "_test$" "" name ${stem})
  plantnerf_add_test(MODULE guidance NAME ${name} SRCS ${src} DEPS plantnerf_guidance plantnerf_synth)
endforeach()
