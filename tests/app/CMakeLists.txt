# CLI tests: run the built `plantnerf` binary (RunPlantnerf) and check its output and exit code.
# One ctest per *_test.cc, named app/<stem without _test>; each links every core module (so a
# test may also build its inputs with the library) and depends on the plantnerf binary.
file(GLOB PLANTNERF_APP_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
set(plantnerf_app_test_deps "")
foreach(module ${PLANTNERF_CORE_MODULES})
  if(TARGET plantnerf_${module})
    list(APPEND plantnerf_app_test_deps plantnerf_${module})
  endif()
endforeach()
foreach(src ${PLANTNERF_APP_TESTS})
  get_filename_component(stem ${src} NAME_WE)
  string(REGEX REPLACE "_test$" "" name ${stem})
  plantnerf_add_test(MODULE app NAME ${name} SRCS ${src} DEPS ${plantnerf_app_test_deps})
  add_dependencies(test_app_${name} plantnerf)
endforeach()
# info_test reads the built-in sample dataset from the source tree.
target_compile_definitions(test_app_info PRIVATE PLANTNERF_RESOURCE_DIR="${PLANTNERF_RESOURCE_DIR}"
  PLANTNERF_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
# hostile_inputs_test runs commands on the built-in sample too.
target_compile_definitions(test_app_hostile_inputs PRIVATE PLANTNERF_RESOURCE_DIR="${PLANTNERF_RESOURCE_DIR}")
# The cluster-style batch test runs a dozen tiny batches: minutes on a loaded machine.
set_tests_properties(app/batch_cluster PROPERTIES TIMEOUT 1200 LABELS slow)

# `cmake --install` into a temporary prefix, moved, still finds its presets (tests/app/install_test.sh).
add_test(NAME app/install COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(app/install PROPERTIES TIMEOUT 120)
