# One ctest per *_test.cc file, named guidance/<stem without _test>. field_guidance trains a small
# field (about a minute on 2 cores) and is labelled slow; so does plant_gap_guidance (a synth
# rosette with a 90° camera gap: guidance and the mesh filter on a real field).
file(GLOB PLANTNERF_GUIDANCE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(src ${PLANTNERF_GUIDANCE_TESTS})
  get_filename_component(stem ${src} NAME_WE)
  string(REGEX REPLACE "_test$" "" name ${stem})
  if(name STREQUAL "field_guidance" OR name STREQUAL "plant_gap_guidance")
    plantnerf_add_test(MODULE guidance NAME ${name} SRCS ${src}
      DEPS plantnerf_guidance plantnerf_train plantnerf_synth plantnerf_mesh plantnerf_eval LABELS slow TIMEOUT 600)
  else()
    plantnerf_add_test(MODULE guidance NAME ${name} SRCS ${src} DEPS plantnerf_guidance plantnerf_synth)
  endif()
endforeach()
