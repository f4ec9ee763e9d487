// Calibration in the pipeline:
//  * the calibration stage of one plant applies a calibration store built elsewhere (from other,
//    held-out calibration plants): it copies the store given with `--calibration DIR` into
//    <project>/calibration/, where mesh and report find it; with none it removes that folder, so a
//    store from an earlier run is never used by mistake;
//  * CalibrateFromPlants builds a store from calibration plants' maps/residuals.bin — what
//    `plantnerf calibrate` and `plantnerf batch` run.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/conformal/calibration_store.h"
#include "core/conformal/residual_file.h"
#include "core/pipeline/stage.h"

namespace plantnerf::pipeline {

// Options of the calibration stage of one plant.
struct CalibrationStageOptions {
  std::filesystem::path store;  // a calibration store folder (calibration.json + scores.bin); empty: none

  // Always valid (the store is checked when it is loaded).
  bool IsValid(std::string* error) const;
  // {"store": absolute path or ""}.
  Json ToJson() const;
};

// What the calibration stage did.
struct CalibrationStageSummary {
  std::filesystem::path store;              // the store applied (empty: none)
  std::filesystem::path installed;          // <project>/calibration (empty: none)
  conformal::CalibrationSummary calibration;  // n, q̂(α) of the store (empty without one)
  std::string message;                      // one line for the CLI
  // {"store", "installed", "calibration": {...}, "message"}.
  Json ToJson() const;
};

// <project>/calibration.
std::filesystem::path ProjectCalibrationDir(const std::filesystem::path& project);

// Applies options.store to `project` (see the top). Throws UserError naming the file when the
// store does not load.
CalibrationStageSummary RunCalibrationStage(const std::filesystem::path& project,
                                            const CalibrationStageOptions& options);

// The stage as the runner sees it (reads the store folder).
StageSpec MakeCalibrationStage(const std::filesystem::path& project,
                               const CalibrationStageOptions& options);

// Reads a plant folder (its maps/residuals.bin) or a residuals.bin path given directly; a file's
// plant is named after the folder two levels up (<plant>/maps/residuals.bin), else its stem.
conformal::PlantResiduals ReadPlantResidualsArgument(const std::filesystem::path& path);

// As ReadPlantResidualsArgument, with each ray's plant flag (conformal::ToStratified).
conformal::StratifiedResiduals ReadStratifiedResidualsArgument(const std::filesystem::path& path);

// Builds a calibration store from `plants` (folders or residual files) with `options` and writes
// it to `output` (scores.bin + calibration.json). With plant flags on every plant, the main
// stratum is options.calibrate_on and the other one (plant / background) is kept as a further
// stratum; with "all", or when any plant has no flags (no masks), the store is pooled over all
// rays, with a note saying why. Throws UserError for invalid options or a bad residual file
// (naming it).
conformal::CalibrationSummary CalibrateFromPlants(const std::vector<std::filesystem::path>& plants,
                                                  const conformal::CalibrationOptions& options,
                                                  const std::filesystem::path& output);

// The lines `plantnerf calibrate` prints: the summary, q̂ and λ̂ per α, where the store went.
std::string CalibrationReport(const conformal::CalibrationSummary& summary,
                              const std::filesystem::path& output);

}  // namespace plantnerf::pipeline
