# bench/cuda (docs/cuda.md): the field reference tool (every build: it writes the CPU reference
# and compares a device against it) and, in CUDA builds, the GPU step benchmark.
# bench/cuda/gpu_check.sh drives both on a GPU machine.
add_executable(plantnerf_field_reference field_reference.cc)
target_link_libraries(plantnerf_field_reference PRIVATE plantnerf_field plantnerf_train CLI11::CLI11)
set_target_properties(plantnerf_field_reference PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PLANTNERF_BIN_DIR})
if(PLANTNERF_WITH_CUDA)
  add_executable(bench_cuda_field_step field_step_bench.cc)
  target_link_libraries(bench_cuda_field_step PRIVATE plantnerf_field plantnerf_train CLI11::CLI11
                        CUDA::cudart_static)
  set_target_properties(bench_cuda_field_step PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PLANTNERF_BIN_DIR})
endif()
