# Benchmarks: each bench/<name>_bench.cc becomes the executable bench_<name>, linked against every
# core module. Long measurements live here, not in the test suite; docs/performance.md says which
# command produced each figure.
file(GLOB PLANTNERF_BENCH_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc)
set(plantnerf_bench_deps "")
foreach(module ${PLANTNERF_CORE_MODULES})
  if(TARGET plantnerf_${module})
    list(APPEND plantnerf_bench_deps plantnerf_${module})
  endif()
endforeach()
foreach(src ${PLANTNERF_BENCH_SRCS})
  get_filename_component(stem ${src} NAME_WE)
  string(REGEX REPLACE "_bench$" "" name ${stem})
  add_executable(bench_${name} ${src})
  target_link_libraries(bench_${name} PRIVATE ${plantnerf_bench_deps})
  set_target_properties(bench_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PLANTNERF_BIN_DIR})
endforeach()

# The viewer's α slider (needs the ui library, so it is not one of the globbed benches above).
if(TARGET plantnerf_ui)
  add_executable(bench_alpha_slider alpha_slider.cc)
  target_link_libraries(bench_alpha_slider PRIVATE plantnerf_ui)
  set_target_properties(bench_alpha_slider PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PLANTNERF_BIN_DIR})
endif()
add_subdirectory(cuda)
