# One ctest per *_test.cc file, named io/<stem without _test>. Other engineers drop their own test
# files in here (mesh_io_test.cc, colmap_runner_test.cc); they link plantnerf_io.
file(GLOB PLANTNERF_IO_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(src ${PLANTNERF_IO_TESTS})
  get_filename_component(stem ${src} NAME_WE)
  string(REGEX REPLACE "_test$" "" name ${stem})
  plantnerf_add_test(MODULE io NAME ${name} SRCS ${src} DEPS plantnerf_io)
endforeach()
# romi_layouts reads small committed fixtures (tests/data/romi: made-up scans of both layouts).
target_compile_definitions(test_io_romi_layouts PRIVATE
  PLANTNERF_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
