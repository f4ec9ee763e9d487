// Training presets: JSON files in resources/presets (fast.json, balanced.json, paper.json) with
// tiny-cuda-nn style inheritance. A preset may name a "parent" preset; the child's keys are merged
// over the parent's recursively (objects merge key by key; any other value, arrays included,
// replaces the parent's). The resolved preset has no "parent" key and records its chain in
// "preset_chain" (child first).
//
// A preset has three sections:
//   "field":    the field config handed to MakeField (core/field/field.h), with "otype"
//   "sampling": ray sampling (core/volume) options
//   "training": TrainOptions keys (core/train/train_options.h)
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/util/json.h"

namespace plantnerf::train {

// The folder presets are looked up in by name: $PLANTNERF_PRESET_DIR if set, else
// ResourceDirectory()/presets (core/util/install_paths.h: $PLANTNERF_RESOURCE_DIR, beside an
// installed binary, else the source tree it was built from).
std::filesystem::path PresetDirectory();

// Names of the presets in PresetDirectory() (file stems of *.json), sorted.
std::vector<std::string> AvailablePresets();

// Recursive merge of `overlay` onto `base` (see the file comment). Returns the merged value.
Json MergeJson(const Json& base, const Json& overlay);

// Loads and resolves a preset by name ("fast" → PresetDirectory()/fast.json) or by path (any
// string containing '/' or ending in ".json"). A parent is resolved the same way, names relative
// to PresetDirectory() and relative paths relative to the child's folder. Throws UserError naming
// the file for an unknown name (listing the available ones), a parse error, a "parent" that is
// not a string, or an inheritance cycle.
Json LoadPreset(const std::string& name_or_path);

}  // namespace plantnerf::train
