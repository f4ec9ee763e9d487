# Fuzz targets of the file readers (docs/fuzzing.md). Every build gets
#  * fuzz_replay: runs a target over its committed seeds (corpus/<target>) and every input that
#    ever crashed it (regressions/<target>), without libFuzzer; ctest fuzz/replay_<target>;
#  * fuzz_seeds: rewrites corpus/ from the project's own writers (fuzz_seeds tests/fuzz/corpus).
# With PLANTNERF_FUZZ=ON (clang, ASan + UBSan) also one libFuzzer executable fuzz_<target> per
# target, and the target fuzz_all that builds them; scripts/fuzz runs them.

# target name : function in fuzz_targets.h (same order as kFuzzTargets)
set(PLANTNERF_FUZZ_TARGETS
  transforms_json:FuzzTransformsJson
  colmap_text:FuzzColmapText
  colmap_binary:FuzzColmapBinary
  romi:FuzzRomi
  ply:FuzzPly
  obj:FuzzObj
  gltf:FuzzGltf
  checkpoint:FuzzCheckpoint
  calibration_store:FuzzCalibrationStore
  residuals:FuzzResiduals
  project_json:FuzzProjectJson
  preset:FuzzPreset
  batch_manifest:FuzzBatchManifest)

add_library(plantnerf_fuzz_targets STATIC
  fuzz_support.cc dataset_fuzz.cc mesh_fuzz.cc binary_fuzz.cc record_fuzz.cc)
target_include_directories(plantnerf_fuzz_targets PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(plantnerf_fuzz_targets PUBLIC plantnerf_pipeline)

add_executable(fuzz_replay replay_main.cc)
target_link_libraries(fuzz_replay PRIVATE plantnerf_fuzz_targets)
target_compile_definitions(fuzz_replay PRIVATE PLANTNERF_FUZZ_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

add_executable(fuzz_seeds fuzz_seeds.cc)
target_link_libraries(fuzz_seeds PRIVATE plantnerf_fuzz_targets)

set(fuzz_executables)
foreach(entry ${PLANTNERF_FUZZ_TARGETS})
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 name)
  list(GET parts 1 function)
  if(PLANTNERF_BUILD_TESTS)
    add_test(NAME fuzz/replay_${name} COMMAND fuzz_replay ${name})
    set_tests_properties(fuzz/replay_${name} PROPERTIES TIMEOUT 120)
  endif()
  if(PLANTNERF_FUZZ)
    add_executable(fuzz_${name} libfuzzer_main.cc)
    target_compile_definitions(fuzz_${name} PRIVATE PLANTNERF_FUZZ_FUNCTION=${function})
    target_link_libraries(fuzz_${name} PRIVATE plantnerf_fuzz_targets)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PLANTNERF_BIN_DIR}/fuzz)
    list(APPEND fuzz_executables fuzz_${name})
  endif()
endforeach()
if(PLANTNERF_FUZZ)
  add_custom_target(fuzz_all DEPENDS ${fuzz_executables} fuzz_replay)
endif()
