# CMake helpers so every module and test is declared the same way (after COLMAP's
# COLMAP_ADD_LIBRARY / COLMAP_ADD_TEST).

# plantnerf_add_library(NAME <target> SRCS <files...> [DEPS <targets...>] [PRIVATE_DEPS <...>])
# Declares a static library `<target>` (e.g. plantnerf_util) with the repo root on its include path.
function(plantnerf_add_library)
  cmake_parse_arguments(ARG "" "NAME" "SRCS;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${ARG_NAME} STATIC ${ARG_SRCS})
  target_include_directories(${ARG_NAME} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${ARG_NAME} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
endfunction()

# plantnerf_add_test(MODULE <module> NAME <name> SRCS <files...> [DEPS <targets...>]
#                    [LABELS <labels...>] [TIMEOUT <s>])
# Builds one GoogleTest executable and registers it as the ctest test `<module>/<name>`, so
# `ctest -R conformal/` runs one module. Label `slow` marks tests that take more than ~30 s.
function(plantnerf_add_test)
  cmake_parse_arguments(ARG "" "MODULE;NAME;TIMEOUT" "SRCS;DEPS;LABELS" ${ARGN})
  string(REPLACE "/" "_" exe_module ${ARG_MODULE})
  set(exe test_${exe_module}_${ARG_NAME})
  add_executable(${exe} ${ARG_SRCS})
  target_link_libraries(${exe} PRIVATE ${ARG_DEPS} plantnerf_test_main)
  add_test(NAME ${ARG_MODULE}/${ARG_NAME} COMMAND ${exe}
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set(timeout 300)
  if(ARG_TIMEOUT)
    set(timeout ${ARG_TIMEOUT})
  endif()
  set_tests_properties(${ARG_MODULE}/${ARG_NAME} PROPERTIES TIMEOUT ${timeout}
    ENVIRONMENT "PLANTNERF_SHARED_DATA=${PLANTNERF_SHARED_DATA_DIR};PLANTNERF_BIN_DIR=${PLANTNERF_BIN_DIR};PLANTNERF_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  if(ARG_LABELS)
    set_tests_properties(${ARG_MODULE}/${ARG_NAME} PROPERTIES LABELS "${ARG_LABELS}")
  endif()
endfunction()
