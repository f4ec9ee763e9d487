# Fuzz targets of the file readers (docs/fuzzing.md). Every build gets
#  * fuzz_replay: runs a target over its committed seeds (corpus/<target>) and every input that
#    ever crashed it (regressions/<target>), without libFuzzer; ctest fuzz/replay_<target>;
#  * fuzz_seeds: rewrites corpus/ from the project's own writers (fuzz_seeds tests/fuzz/corpus).
# With PLANTNERF_FUZZ=ON (clang, ASan + UBSan) also one libFuzzer executable fuzz_<target> per
# target, and the target fuzz_all that builds them; scripts/fuzz runs them.

# target name : function in fuzz_targets.h : source : the one library it needs (same order as
# kFuzzTargets). Each fuzz_<name> links only its own library, so the readers' targets build
# (and run) long before the whole tree has compiled.
set(PLANTNERF_FUZZ_TARGETS
  transforms_json:FuzzTransformsJson:dataset_fuzz:plantnerf_io
  colmap_text:FuzzColmapText:dataset_fuzz:plantnerf_io
  colmap_binary:FuzzColmapBinary:dataset_fuzz:plantnerf_io
  romi:FuzzRomi:dataset_fuzz:plantnerf_io
  ply:FuzzPly:mesh_fuzz:plantnerf_io
  obj:FuzzObj:mesh_fuzz:plantnerf_io
  gltf:FuzzGltf:mesh_fuzz:plantnerf_io
  checkpoint:FuzzCheckpoint:checkpoint_fuzz:plantnerf_train
  calibration_store:FuzzCalibrationStore:conformal_fuzz:plantnerf_conformal
  residuals:FuzzResiduals:conformal_fuzz:plantnerf_conformal
  project_json:FuzzProjectJson:record_fuzz:plantnerf_pipeline
  preset:FuzzPreset:preset_fuzz:plantnerf_train
  batch_manifest:FuzzBatchManifest:record_fuzz:plantnerf_pipeline)
set(PLANTNERF_FUZZ_SOURCES dataset_fuzz mesh_fuzz checkpoint_fuzz conformal_fuzz record_fuzz preset_fuzz)

add_library(plantnerf_fuzz_support STATIC fuzz_support.cc)
target_include_directories(plantnerf_fuzz_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(plantnerf_fuzz_support PUBLIC plantnerf_util)

set(all_sources)
foreach(src ${PLANTNERF_FUZZ_SOURCES})
  list(APPEND all_sources ${src}.cc)
endforeach()
add_executable(fuzz_replay replay_main.cc ${all_sources})
target_link_libraries(fuzz_replay PRIVATE plantnerf_fuzz_support plantnerf_pipeline)
target_compile_definitions(fuzz_replay PRIVATE PLANTNERF_FUZZ_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

add_executable(fuzz_seeds fuzz_seeds.cc)
target_link_libraries(fuzz_seeds PRIVATE plantnerf_fuzz_support plantnerf_pipeline)

set(fuzz_executables)
foreach(entry ${PLANTNERF_FUZZ_TARGETS})
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 name)
  list(GET parts 1 function)
  list(GET parts 2 source)
  list(GET parts 3 library)
  if(PLANTNERF_BUILD_TESTS)
    add_test(NAME fuzz/replay_${name} COMMAND fuzz_replay ${name})
    set_tests_properties(fuzz/replay_${name} PROPERTIES TIMEOUT 120)
  endif()
  if(PLANTNERF_FUZZ)
    add_executable(fuzz_${name} libfuzzer_main.cc ${source}.cc)
    target_compile_definitions(fuzz_${name} PRIVATE PLANTNERF_FUZZ_FUNCTION=${function})
    target_link_libraries(fuzz_${name} PRIVATE plantnerf_fuzz_support ${library})
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PLANTNERF_BIN_DIR}/fuzz)
    list(APPEND fuzz_executables fuzz_${name})
  endif()
endforeach()
if(PLANTNERF_FUZZ)
  add_custom_target(fuzz_all DEPENDS ${fuzz_executables} fuzz_replay)
endif()
