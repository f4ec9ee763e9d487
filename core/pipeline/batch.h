// A batch of plants (manifest schema in docs/formats.md "Batch manifest").
// Layout: <batch>/manifest.json, <batch>/<plant name>/ = a plant project, <batch>/calibration/ =
// the store built from the calibration plants, <batch>/batch.json = what ran.
//
// Order: (1) every plant one after another (all cores each): train and calibration plants run
// all stages without a calibration store, test plants run up to the uncertainty stage;
// (2) the calibration plants' held-out residuals (<plant>/maps/residuals.bin) → <batch>/calibration;
// (3) the test plants run calibration → mesh → guide → report with that store. Every step resumes
// like `plantnerf run` (the calibration step is a stage recorded in batch.json).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/pipeline/runner.h"
#include "core/pipeline/stage.h"
#include "core/util/json.h"

namespace plantnerf::pipeline {

// One plant of a manifest.
struct BatchPlant {
  std::string name;  // folder name of its project: [A-Za-z0-9_.-], unique
  std::string role;  // "train", "calibration" or "test"
  RunOptions options;  // the manifest's defaults with the plant's overrides (input resolved)
};

// A parsed manifest.
struct BatchManifest {
  std::filesystem::path path;     // the manifest file
  std::string name;               // batch name
  Json raw;                       // the file's content
  std::vector<BatchPlant> plants; // in manifest order
};

// Reads and validates a manifest: {"name", "defaults": {run options}, "plants": [{"name",
// "input", "role", run-option overrides...}]}. Paths are relative to the manifest's folder.
// Throws UserError naming the file and the key (e.g. "m.json: plants[2].role") for a missing
// or wrong key, a duplicate or unsafe plant name, an unknown role, or a plant input that does
// not exist.
BatchManifest ReadBatchManifest(const std::filesystem::path& path);

// What a batch run did.
struct BatchSummary {
  std::filesystem::path batch_dir;  // the batch folder
  std::vector<PlantRunSummary> plants;  // every plant run (test plants twice: before and after calibration)
  std::string calibration;          // "done", "skipped", "none (no calibration plants)"
  bool interrupted = false;         // a stage was stopped
  double wall_s = 0.0;
  // {"batch", "plants": [...], "calibration", "interrupted", "wall_s"}.
  Json ToJson() const;
  // One line per plant and stage with times.
  std::string TimeTable() const;
};

// Runs the batch (see the top) into `batch_dir` (the manifest's folder when empty; the manifest
// is copied there as manifest.json when it lives elsewhere). With options.force every stage
// reruns. Stops at the first interrupted stage; rethrows errors after recording them.
BatchSummary RunBatch(const BatchManifest& manifest, const std::filesystem::path& batch_dir,
                      bool force, const StageContext& context, bool print = true);

}  // namespace plantnerf::pipeline
