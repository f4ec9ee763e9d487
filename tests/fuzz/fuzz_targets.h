// Every fuzz target of tests/fuzz, by name. Each is a plain function, so one source serves both
// the libFuzzer executable fuzz_<name> (libfuzzer_main.cc) and the replay test (replay_main.cc),
// which links it without libFuzzer and runs it over the committed seeds and regression inputs.
#pragma once

#include "tests/fuzz/fuzz_support.h"

namespace plantnerf::fuzz {

// Each takes one fuzz input (see fuzz_support.h for the sections format) and returns 0; a
// finding escapes as an exception or a sanitizer report.
int FuzzTransformsJson(const uint8_t* data, size_t size);  // transforms.json via LoadDataset
int FuzzColmapText(const uint8_t* data, size_t size);      // sections cameras/images/points3D.txt
int FuzzColmapBinary(const uint8_t* data, size_t size);    // sections cameras/images/points3D.bin
int FuzzRomi(const uint8_t* data, size_t size);            // a ROMI scan's metadata (sections)
int FuzzPly(const uint8_t* data, size_t size);             // one .ply file
int FuzzObj(const uint8_t* data, size_t size);             // one .obj file
int FuzzGltf(const uint8_t* data, size_t size);            // one .glb (magic glTF) or .gltf file
int FuzzCheckpoint(const uint8_t* data, size_t size);      // checkpoint.bin (+ the model it holds)
int FuzzCalibrationStore(const uint8_t* data, size_t size);  // calibration.json + scores.bin
int FuzzResiduals(const uint8_t* data, size_t size);       // maps/residuals.bin
int FuzzProjectJson(const uint8_t* data, size_t size);     // project.json as plantnerf run reads it
int FuzzPreset(const uint8_t* data, size_t size);          // a preset (+ parent presets, sections)
int FuzzBatchManifest(const uint8_t* data, size_t size);   // a batch manifest (+ plant inputs)

// A target's name (the folder of its seeds and regressions) and function.
struct FuzzTarget {
  const char* name;
  FuzzFunction function;
};

// All targets, in the order scripts/fuzz runs them.
inline constexpr FuzzTarget kFuzzTargets[] = {
    {"transforms_json", FuzzTransformsJson},
    {"colmap_text", FuzzColmapText},
    {"colmap_binary", FuzzColmapBinary},
    {"romi", FuzzRomi},
    {"ply", FuzzPly},
    {"obj", FuzzObj},
    {"gltf", FuzzGltf},
    {"checkpoint", FuzzCheckpoint},
    {"calibration_store", FuzzCalibrationStore},
    {"residuals", FuzzResiduals},
    {"project_json", FuzzProjectJson},
    {"preset", FuzzPreset},
    {"batch_manifest", FuzzBatchManifest},
};

}  // namespace plantnerf::fuzz
