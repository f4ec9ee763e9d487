# One ctest per *_test.cc file, named geometry/<stem without _test>. Drop a file in to add a test.
file(GLOB PLANTNERF_GEOMETRY_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(src ${PLANTNERF_GEOMETRY_TESTS})
  get_filename_component(stem ${src} NAME_WE)
  string(REGEX REPLACE "_test$" "" name ${stem})
  plantnerf_add_test(MODULE geometry NAME ${name} SRCS ${src} DEPS plantnerf_geometry)
endforeach()
