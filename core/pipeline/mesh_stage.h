// The mesh stage: uncertainty-filtered marching cubes of a trained
// project's model, exports and traits. The grid covers the plant box of the masks' visual hull
// (density zeroed outside the hull) with a voxel of one training pixel at the plant; without
// usable masks, the occupancy grid's box (traits.json "box_source" says which). Writes
//   <project>/mesh/plant.glb, plant.ply                       (filtered, see MeshOptions)
//   <project>/mesh/plant_unfiltered.glb, plant_unfiltered.ply
//   <project>/mesh/traits.json                                (traits, ranges, options, summary)
// q̂(α) comes from `cal` or <project>/calibration/ (plantnerf calibrate); without a store nothing
// is filtered and the summary says so. `plantnerf mesh` is a thin wrapper around RunMeshStage.
#pragma once

#include <filesystem>
#include <string>

#include "core/io/dataset.h"
#include "core/mesh/extract.h"
#include "core/mesh/traits.h"
#include "core/mesh/visual_hull.h"
#include "core/util/json.h"

namespace plantnerf {
class ThreadPool;
}

namespace plantnerf::pipeline {

// Options of the mesh stage (the flags of `plantnerf mesh`).
struct MeshStageOptions {
  std::string checkpoint;  // checkpoint file; empty: <project>/model/checkpoint.bin
  std::string cal;         // calibration store folder; empty: <project>/calibration (if present)
  std::string units;       // length unit of the world; empty: "mm" for ROMI datasets, else "unknown"
  double alpha = 0.1;      // miscoverage level α of q̂(α), in (0, 1)
  double factor = 1.5;     // filter factor (MeshOptions::filter_factor), > 0
  // Filter rule (mesh::FilterRule): "halfwidth" (default: remove where factor·q̂·sqrt(U_total + ε)
  // > τ) or "paper" (remove where U_total > factor·q̂).
  std::string filter_rule = "halfwidth";
  double color_tolerance = 1.2;  // τ of the "halfwidth" rule (MeshOptions::color_tolerance), > 0
  bool filter = true;      // false: plant.* equals plant_unfiltered.*
  // Grid points along the longest side of the plant box (16…1024); 0 (default): automatic, the
  // voxel is `voxel_factor` training pixels at the plant (mesh/footprint.h), capped by the
  // 1024-point side and the grid-point budget.
  int resolution = 0;
  double voxel_factor = 1.0;  // automatic voxel in training pixels at the plant, > 0
  // Mesh the plant box of the masks' visual hull and zero the density outside the hull (true);
  // without usable masks, or false: the occupancy grid's box, as before.
  bool use_masks = true;
  mesh::VisualHullOptions hull;  // the visual hull's options
  // Density iso-level (unit-box units); 0: automatic, the highest ln 2 / (k · grid spacing),
  // k = 1, √2, 2 … 32, whose mesh's largest component holds connected_fraction of the faces.
  float iso = 0.0f;
  double connected_fraction = 0.9;  // of the automatic iso, in [0, 1]; 0: ln 2 / grid spacing
  // The automatic iso also wants the largest component this fraction of the visual hull's plant
  // height tall, in [0, 1] (0: no height target; unused without a hull).
  double connected_height = 0.9;
  // The automatic iso stops before a rung with more of its vertices outside the plant masks
  // than the first rung (ln 2 / spacing) by more than this fraction, in [0, 1] (1: no such stop;
  // unused without masks).
  double max_outside_fraction = 0.02;
  int passes = 8;          // MC-dropout passes per point (≥ 2)
  // Validates the options; writes what is wrong to `error` (may be null).
  bool IsValid(std::string* error = nullptr) const;
  // The options as JSON.
  Json ToJson() const;
};

// What the mesh stage did.
struct MeshStageSummary {
  mesh::MeshSummary mesh;          // the extraction summary
  mesh::PlantTraits filtered;      // traits of plant.*
  mesh::PlantTraits unfiltered;    // traits of plant_unfiltered.*
  std::string units = "unknown";   // length unit of the traits
  double q_hat = 0.0;              // q̂(α) used (+∞ when none)
  std::string q_hat_source = "none";  // calibration folder, or "none"
  std::filesystem::path out_dir;   // <project>/mesh
  Json report;                     // traits.json content
  std::string message;             // lines for the CLI / GUI
  // traits.json content (the report).
  Json ToJson() const;
};

// The project's posed frames with their plant masks (masks/ when the masks stage ran, else the
// dataset's own; frames whose mask cannot be read get none, with a warning).
std::vector<mesh::MaskedView> LoadMaskedViews(const std::filesystem::path& project, Dataset dataset);

// Runs the stage on `project` (needs model/checkpoint.bin or options.checkpoint). `pool` may be
// null (one thread). Throws UserError for invalid options or inputs.
MeshStageSummary RunMeshStage(const std::filesystem::path& project, const MeshStageOptions& options,
                              ThreadPool* pool);

}  // namespace plantnerf::pipeline
