// Per-plant status files of a batch: <batch>/status/<plant>.json, one per plant, each written only
// by the process that runs that plant (atomically), so array tasks of a scheduler, shards and a
// shell loop never write the same file. `plantnerf batch --status` reads them into a table.
//
//   {"plant", "role", "phase": "plants"|"test", "state": "running"|"done"|"failed"|"interrupted",
//    "stage": the stage that failed (or ""), "reason": the error (or ""), "updated": "<UTC>",
//    "host", "pid", "job": "$SLURM_JOB_ID" / "$SLURM_ARRAY_JOB_ID_$SLURM_ARRAY_TASK_ID" (or "")}
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/util/json.h"

namespace plantnerf::pipeline {

struct BatchManifest;

// What one status file says.
struct PlantStatus {
  std::string plant;   // plant name (its folder)
  std::string role;    // "train", "calibration" or "test"
  std::string phase;   // "plants" (all stages; test plants up to their maps) or "test" (a test
                       // plant's calibration → report); empty: never run
  std::string state;   // "running", "done", "failed", "interrupted"; empty: never run
  std::string stage;   // the stage that failed (failed only)
  std::string reason;  // the error (failed) or a note
  std::string updated; // UTC time of the write
  std::string host;    // machine that ran it
  int64_t pid = 0;     // its process id
  std::string job;     // the scheduler's job id (Slurm), empty otherwise

  // The file's JSON (see the top).
  Json ToJson() const;
  // Reads ToJson's object; missing keys stay empty. Throws UserError naming `context` for a
  // value of the wrong type.
  static PlantStatus FromJson(const Json& j, const std::string& context);
  // True when the plant has finished every stage it has: train and calibration plants after the
  // "plants" phase, test plants after the "test" phase.
  bool Finished() const;
  // The table's word: "done", "running", "failed", "interrupted", "pending" (never run) or
  // "pending (calibration)" (a test plant whose maps are done, waiting for the store).
  std::string Summary() const;
};

// <batch>/status/<plant>.json.
std::filesystem::path PlantStatusPath(const std::filesystem::path& batch_dir,
                                      const std::string& plant);

// Fills host, pid, job and updated, and writes `status` atomically.
void WritePlantStatus(const std::filesystem::path& batch_dir, PlantStatus status);

// The status of `plant`, or one with an empty state when it never ran. Throws UserError naming
// the file when it is not a status object.
PlantStatus ReadPlantStatus(const std::filesystem::path& batch_dir, const std::string& plant,
                            const std::string& role);

// The status of every plant of `manifest`, in manifest order.
std::vector<PlantStatus> ReadBatchStatus(const BatchManifest& manifest,
                                         const std::filesystem::path& batch_dir);

// A table "plant  role  status  stage  updated  job  reason", one row per plant, then counts
// ("4 plants: 2 done, 1 failed, 1 pending") and, for a running plant, its current stage read
// from its project.json.
std::string BatchStatusTable(const std::vector<PlantStatus>& plants,
                             const std::filesystem::path& batch_dir);

// {"plants": [status...], "counts": {"done": n, ...}}.
Json BatchStatusJson(const std::vector<PlantStatus>& plants);

}  // namespace plantnerf::pipeline
