# Fuzz targets of the file readers (docs/fuzzing.md). Every build gets
#  * fuzz_replay: runs a target over its committed seeds (corpus/<target>) and every input that
#    ever crashed it (regressions/<target>), without libFuzzer; ctest fuzz/replay_<target>;
#  * fuzz_seeds: rewrites corpus/ from the project's own writers (fuzz_seeds tests/fuzz/corpus).
# With PLANTNERF_FUZZ=ON (clang, ASan + UBSan) also one libFuzzer executable fuzz_<target> per
# target, and the target fuzz_all that builds them; scripts/fuzz runs them.

# target name : function in fuzz_targets.h : source (same order as kFuzzTargets). Each
# fuzz_<name> links only the library of its source, so the readers' targets build (and run)
# long before the whole tree has compiled.
set(PLANTNERF_FUZZ_TARGETS
  transforms_json:FuzzTransformsJson:dataset_fuzz
  colmap_text:FuzzColmapText:dataset_fuzz
  colmap_binary:FuzzColmapBinary:dataset_fuzz
  romi:FuzzRomi:dataset_fuzz
  ply:FuzzPly:mesh_fuzz
  obj:FuzzObj:mesh_fuzz
  gltf:FuzzGltf:mesh_fuzz
  checkpoint:FuzzCheckpoint:checkpoint_fuzz
  calibration_store:FuzzCalibrationStore:conformal_fuzz
  residuals:FuzzResiduals:conformal_fuzz
  project_json:FuzzProjectJson:record_fuzz
  preset:FuzzPreset:preset_fuzz
  batch_manifest:FuzzBatchManifest:record_fuzz)
# source : the library its readers live in
set(PLANTNERF_FUZZ_SOURCES dataset_fuzz:plantnerf_io mesh_fuzz:plantnerf_io
  checkpoint_fuzz:plantnerf_train conformal_fuzz:plantnerf_conformal
  record_fuzz:plantnerf_pipeline preset_fuzz:plantnerf_train)

add_library(plantnerf_fuzz_support STATIC fuzz_support.cc)
target_include_directories(plantnerf_fuzz_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(plantnerf_fuzz_support PUBLIC plantnerf_util)

# One static library per source (compiled once, shared by its targets and fuzz_replay).
set(all_sources)
foreach(entry ${PLANTNERF_FUZZ_SOURCES})
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 src)
  list(GET parts 1 library)
  add_library(plantnerf_${src} STATIC ${src}.cc)
  target_link_libraries(plantnerf_${src} PUBLIC plantnerf_fuzz_support ${library})
  list(APPEND all_sources plantnerf_${src})
endforeach()
add_executable(fuzz_replay replay_main.cc)
target_link_libraries(fuzz_replay PRIVATE ${all_sources} plantnerf_pipeline)
target_compile_definitions(fuzz_replay PRIVATE PLANTNERF_FUZZ_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

add_executable(fuzz_seeds fuzz_seeds.cc)
target_link_libraries(fuzz_seeds PRIVATE plantnerf_fuzz_support plantnerf_pipeline)
target_compile_definitions(fuzz_seeds PRIVATE PLANTNERF_RESOURCE_DIR="${PLANTNERF_RESOURCE_DIR}")

set(fuzz_executables)
foreach(entry ${PLANTNERF_FUZZ_TARGETS})
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 name)
  list(GET parts 1 function)
  list(GET parts 2 source)
  if(PLANTNERF_BUILD_TESTS)
    add_test(NAME fuzz/replay_${name} COMMAND fuzz_replay ${name})
    set_tests_properties(fuzz/replay_${name} PROPERTIES TIMEOUT 120)
  endif()
  if(PLANTNERF_FUZZ)
    add_executable(fuzz_${name} libfuzzer_main.cc)
    target_compile_definitions(fuzz_${name} PRIVATE PLANTNERF_FUZZ_FUNCTION=${function})
    target_link_libraries(fuzz_${name} PRIVATE plantnerf_${source})
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PLANTNERF_BIN_DIR}/fuzz)
    list(APPEND fuzz_executables fuzz_${name})
  endif()
endforeach()
if(PLANTNERF_FUZZ)
  add_custom_target(fuzz_all DEPENDS ${fuzz_executables} fuzz_replay)
endif()
