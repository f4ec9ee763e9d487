# One ctest per *_test.cc file, named mesh/<stem without _test>.
file(GLOB PLANTNERF_MESH_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(src ${PLANTNERF_MESH_TESTS})
  get_filename_component(stem ${src} NAME_WE)
  string(REGEX REPLACE "_test$" "" name ${stem})
  plantnerf_add_test(MODULE mesh NAME ${name} SRCS ${src} DEPS plantnerf_mesh plantnerf_eval)
endforeach()
