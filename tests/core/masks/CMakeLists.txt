# One ctest per *_test.cc file, named masks/<stem without _test>. romi_virtual reads
# ../shared/data/romi-arabidopsis-virtual and skips itself when it is absent.
file(GLOB PLANTNERF_MASKS_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(src ${PLANTNERF_MASKS_TESTS})
  get_filename_component(stem ${src} NAME_WE)
  string(REGEX REPLACE "_test$" "" name ${stem})
  plantnerf_add_test(MODULE masks NAME ${name} SRCS ${src} DEPS plantnerf_masks plantnerf_io)
endforeach()
# mask_sources reads the committed ROMI fixtures (tests/data/romi) and adds masks to a copy.
target_compile_definitions(test_masks_mask_sources PRIVATE
  PLANTNERF_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
