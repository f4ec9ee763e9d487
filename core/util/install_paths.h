// Where the running binary and its resources are, so an installed copy (`cmake --install`) works
// from any prefix and a build tree works from its source tree.
//
//   <prefix>/bin/plantnerf, <prefix>/bin/plantnerf-viewer
//   <prefix>/share/plantnerf/presets/*.json, <prefix>/share/plantnerf/shaders/*
#pragma once

#include <filesystem>

namespace plantnerf {

// The running binary (/proc/self/exe); empty when it cannot be read.
std::filesystem::path ExecutablePath();

// The resources folder (holding presets/ and shaders/), the first that applies of:
// $PLANTNERF_RESOURCE_DIR; <binary's folder>/../share/plantnerf when it holds presets/ (an
// installed copy); `source_tree_dir`, the source tree's resources/ the binary was built from (a
// build tree; the library that reads resources passes its compiled-in path).
std::filesystem::path ResourceDirectory(const std::filesystem::path& source_tree_dir);

}  // namespace plantnerf
