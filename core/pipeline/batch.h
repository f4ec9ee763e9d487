// A batch of plants (manifest schema in docs/formats.md "Batch manifest").
// Layout: <batch>/manifest.json, <batch>/<plant name>/ = a plant project, <batch>/calibration/ =
// the store built from the calibration plants, <batch>/batch.json = what ran.
//
// Order: (1) every plant one after another (all cores each): train and calibration plants run
// all stages without a calibration store, test plants run up to the uncertainty stage;
// (2) the calibration plants' held-out residuals (<plant>/maps/residuals.bin) → <batch>/calibration;
// (3) the test plants run calibration → mesh → guide → report with that store. Every step resumes
// like `plantnerf run` (the calibration step is a stage recorded in batch.json). Each step can run
// on its own (BatchPhase) for a subset of plants (--plant, --shard), as a scheduler's jobs do;
// <batch>/status/<plant>.json says how each plant stands (batch_status.h).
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

// Which part of a batch one call runs. A scheduler runs the parts as separate jobs (slurm.h): the
// plants (an array, one task per plant), then the calibration, then the test plants (an array),
// then the summary; a local run does all of them in order.
enum class BatchPhase {
  kAll,        // every part below, in order (default)
  kPlants,     // train and calibration plants: every stage; test plants: up to their maps
  kCalibrate,  // the store from the calibration plants that finished their maps
  kTest,       // test plants: calibration → mesh → guide → report with the store
  kSummary,    // reads the status files: batch.json's plant table and the list of failures
};
// "all", "plants", "calibrate", "test", "summary".
std::string BatchPhaseName(BatchPhase phase);
// The inverse of BatchPhaseName; throws UserError naming `option` and listing the phases.
BatchPhase ParseBatchPhase(const std::string& text, const std::string& option);

// How RunBatch runs (the flags of `plantnerf batch`).
struct BatchRunOptions {
  BatchPhase phase = BatchPhase::kAll;  // which part to run (--phase; default all)
  std::vector<std::string> plants;      // only these plants (--plant; default: every plant)
  int shard_index = 0;                  // --shard I/N: the plants whose manifest index i has
  int shard_count = 1;                  // i % N == I (I in 0…N-1; default 0/1: all)
  bool keep_going = true;               // a failed plant is recorded and the others go on
                                        // (default); false: stop at the first failure
  bool force = false;                   // rerun every stage of the selected plants
  double checkpoint_minutes = -1;       // ≥ 0: every plant's checkpoint_minutes (run options);
                                        // < 0 (default): the manifest's
  bool print = true;                    // one line per stage on stderr

  // Shard in range, checkpoint minutes finite; writes the first problem to `error`.
  bool IsValid(std::string* error) const;
};

// Parses "I/N" (0 ≤ I < N) into `index` and `count`; throws UserError naming `option` otherwise.
void ParseShard(const std::string& text, const std::string& option, int* index, int* count);

// The plants of `manifest` that `options` selects (--plant names, then --shard), in manifest
// order. Throws UserError for a --plant name the manifest does not have.
std::vector<const BatchPlant*> SelectBatchPlants(const BatchManifest& manifest,
                                                 const BatchRunOptions& options);

// A plant that failed: what, where and why.
struct PlantFailure {
  std::string plant;
  std::string phase;    // "plants" or "test"
  std::string stage;    // the stage that threw (or "" when it failed before any stage)
  std::string message;  // the error
  // {"plant", "phase", "stage", "message"}.
  Json ToJson() const;
};

// What a batch run did.
struct BatchSummary {
  std::filesystem::path batch_dir;  // the batch folder
  std::vector<PlantRunSummary> plants;  // every plant run (test plants twice: before and after calibration)
  std::string calibration;          // "done", "skipped", "failed: ...", "none (no calibration plants)" or
                                    // "not run (this phase)"
  int calibration_plants_used = 0;  // calibration plants whose residuals built the store
  int calibration_plants_total = 0; // calibration plants in the manifest
  std::vector<PlantFailure> failures;  // plants that failed in this call, in order
  bool interrupted = false;         // a stage was stopped
  double wall_s = 0.0;
  // {"batch", "plants": [...], "calibration", "calibration_plants_used",
  //  "calibration_plants_total", "failed": [...], "interrupted", "wall_s"}.
  Json ToJson() const;
  // One line per plant and stage with times, then the failed plants with their errors.
  std::string TimeTable() const;
};

// Runs `options.phase` of the batch (see BatchPhase) for the selected plants into `batch_dir`
// (the manifest's folder when empty; the manifest is copied there as manifest.json when it lives
// elsewhere). Each plant's outcome goes to its status file (batch_status.h); the whole-batch
// phases (all, summary) also write batch.json. With keep_going a plant's failure is recorded
// and the next plant runs; the calibration uses the calibration plants that finished and says
// how many; a test plant whose maps or store are missing fails with that reason. Stops at the
// first interrupted stage. Paths in the plants' project.json are relative to the batch folder's
// contents, so the folder can be moved or copied and still resumes.
BatchSummary RunBatch(const BatchManifest& manifest, const std::filesystem::path& batch_dir,
                      const BatchRunOptions& options, const StageContext& context);

}  // namespace plantnerf::pipeline
