// The uncertainty stage: K-pass MC-Dropout maps of a trained model (core/uncertainty/maps.h) into
// <project>/maps/ — float TIFFs, heatmap PNGs, uncertainty.json and, from the held-out views, the
// plant's residual file maps/residuals.bin that calibration reads. `plantnerf uncertainty` and the
// pipeline both call RunUncertaintyStage. For a synth plant (a gt_mesh.ply with region labels in
// the dataset folder, or in the folder its poses were imported from) every held-out ray also gets
// the region of the ground-truth surface it sees (core/synth/region_rays.h), stored in the
// residual file (version 2) for the per-region table.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/pipeline/stage.h"
#include "core/uncertainty/maps.h"

namespace plantnerf::pipeline {

// Options of the uncertainty stage.
struct UncertaintyStageOptions {
  std::filesystem::path checkpoint;  // empty (default): <project>/model/checkpoint.bin
  std::filesystem::path output;      // maps folder; empty (default): <project>/maps
  std::vector<int> views;            // view indices over all frames; empty: every held-out view
  bool all_views = false;            // every view, training views too (default false)
  uncertainty::MapsOptions maps;     // K, seed, heatmaps, colormap
  // Ground-truth mesh with a "region" vertex scalar, in the dataset's world frame, for the
  // per-ray region labels; empty (default): FindRegionMesh of the dataset (none: no labels).
  std::filesystem::path regions_mesh;

  // The maps options are valid and view indices ≥ 0.
  bool IsValid(std::string* error) const;
  // The options as JSON.
  Json ToJson() const;
};

// The synth ground-truth mesh of a dataset folder, when its cameras are in the mesh's frame:
// `dataset_root`/gt_mesh.ply, or gt_mesh.ply of the folder the poses were imported from
// (`dataset_root`/pose_summary.json with method "import"). Empty when there is none.
std::filesystem::path FindRegionMesh(const std::filesystem::path& dataset_root);

// Renders the maps (see the top of this file). Throws UserError when the model has no held-out
// views and none were asked for, or for a bad checkpoint.
uncertainty::MapsSummary RunUncertaintyStage(const std::filesystem::path& project,
                                             const UncertaintyStageOptions& options,
                                             const StageContext& context);

// The stage as the runner sees it: reads the checkpoint, writes maps/uncertainty.json and
// maps/residuals.bin.
StageSpec MakeUncertaintyStage(const std::filesystem::path& project,
                               const UncertaintyStageOptions& options);

}  // namespace plantnerf::pipeline
