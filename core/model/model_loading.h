// Loading a trained model for inference: the checkpoint rebuilt into fields, grid and scene box,
// plus the "data" section of its config that says which dataset it was trained on and how the
// views were made (so render, uncertainty, mesh, guidance and the viewer rebuild the same views).
#pragma once

#include <filesystem>

#include "core/model/checkpoint.h"
#include "core/model/training_data.h"
#include "core/util/json.h"
#include "core/util/threads.h"

namespace plantnerf::model {

// The "data" section saved in the config: how the training data was made, so `render` can
// rebuild the same views: {"dataset", "downscale", "holdout_every", "max_frames"}.
Json DataSectionJson(const std::filesystem::path& dataset, const TrainingDataOptions& options);
// Reads it back (background from the training section is applied by the caller).
TrainingDataOptions DataOptionsFromJson(const Json& data, std::filesystem::path* dataset);

// A trained model and the dataset it was trained on: what every command that uses a model needs.
struct TrainedModel {
  LoadedModel model;                 // fields, occupancy grid, scene box, sampling
  std::filesystem::path dataset;     // the dataset named in config["data"] (empty when absent)
  TrainingDataOptions data_options;  // how the views were made, the training background included
  bool has_data = false;             // config["data"] was present
};

// Reads `checkpoint_path`, rebuilds the model, attaches `pool` (may be null) to its fields, and
// reads which dataset it was trained on. With `require_data`, a checkpoint that does not name its
// dataset is a UserError naming the file.
TrainedModel LoadTrainedModel(const std::filesystem::path& checkpoint_path, ThreadPool* pool,
                              bool require_data = true);

}  // namespace plantnerf::model
