// Checkpoints (model/checkpoint.bin): everything a run needs to resume BIT-EXACTLY — the resolved
// config (JSON, so the model can be rebuilt without the preset files), the step, the RNG state,
// the parameters, the Adam moments, the occupancy grid and the controller's own state (learning-
// rate scale after rollbacks, early-stop counters).
//
// Format (little-endian): "PNCKPT\0\1" magic, u32 version, then length-prefixed fields in the
// order of the struct below, and a trailing FNV-1a 64 checksum of every preceding byte. Written
// atomically (WriteFileAtomic): an interrupted write never leaves a truncated checkpoint.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/field/field.h"
#include "core/field/occupancy_grid.h"
#include "core/model/ray_renderer.h"
#include "core/util/json.h"
#include "core/util/rng.h"

namespace plantnerf::model {

// The saved state of a training run.
struct Checkpoint {
  Json config;                  // resolved config: name, field, coarse_field, occupancy,
                                // sampling, training, scene_box
  int64_t step = 0;             // steps completed
  Rng::State rng;               // the batch sampler's RNG
  double lr_scale = 1.0;        // learning-rate factor (halved by each NaN rollback)
  int32_t rollbacks = 0;        // rollbacks so far
  double best_heldout_psnr = 0; // early stop: best held-out PSNR (NaN: none yet)
  int32_t evals_since_best = 0; // early stop: evaluations without improvement
  int64_t adam_step = 0;        // Adam's step count
  std::vector<std::string> block_names;          // every parameter block, fine field first
  std::vector<std::vector<float>> values;        // per block
  std::vector<std::vector<float>> adam_m;        // per block (may be empty: no optimiser state)
  std::vector<std::vector<float>> adam_v;        // per block
  OccupancyGrid::State grid;                     // occupancy grid
};

// Writes `checkpoint` to `path` atomically. Throws UserError when the folder is not writable.
void WriteCheckpoint(const std::filesystem::path& path, const Checkpoint& checkpoint);

// Reads a checkpoint. Throws UserError naming the file for a missing file, a wrong magic or
// version, a truncated file or a checksum mismatch.
Checkpoint ReadCheckpoint(const std::filesystem::path& path);

// A model rebuilt from a checkpoint, ready to render.
struct LoadedModel {
  Json config;                            // the resolved config
  std::unique_ptr<Field> field;           // fine field
  std::unique_ptr<Field> coarse_field;    // hierarchical presets only
  std::unique_ptr<OccupancyGrid> grid;    // occupancy grid
  SceneBox box;                           // world ↔ unit box
  SamplingOptions sampling;               // sampling of the preset
  float background[3] = {0, 0, 0};        // training background colour
  int64_t step = 0;                       // steps trained

  // Pointers for RenderRays.
  ModelView View() const;
};

// Builds the fields from config["field"] (and "coarse_field"), the grid from
// config["occupancy"], and loads the parameters and grid state of `checkpoint`. Throws
// UserError when the blocks do not match the config.
LoadedModel ModelFromCheckpoint(const Checkpoint& checkpoint);

// The scene box as JSON {"min_in_world": [x,y,z], "scale": s} and back.
Json SceneBoxToJson(const SceneBox& box);
SceneBox SceneBoxFromJson(const Json& j, const std::string& context);

}  // namespace plantnerf::model
