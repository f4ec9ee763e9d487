// The one loader every stage after training uses (uncertainty, mesh, guidance, render, eval, the
// viewer): the trained model of a project, the dataset it was trained on, the cameras' up axis
// and the units of the world.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/io/dataset.h"
#include "core/mesh/traits.h"
#include "core/model/model_loading.h"
#include "core/project/layout.h"
#include "core/util/threads.h"

namespace plantnerf::project {

// What LoadProjectModel loads.
struct ProjectModelOptions {
  std::filesystem::path checkpoint;  // empty: the project's model/checkpoint.bin
  ThreadPool* pool = nullptr;        // attached to the fields (may be null)
  bool require_data = true;          // a checkpoint that does not name its dataset is a UserError
  bool load_dataset = true;          // read the dataset's cameras (images are not checked)
  std::string units;                 // non-empty: overrides the dataset's units
};

// A trained model with its dataset, ready for any downstream stage.
struct ProjectModel {
  std::filesystem::path checkpoint;  // the checkpoint that was read
  model::TrainedModel trained;       // model, dataset path, data options
  std::optional<Dataset> dataset;    // the trained dataset's cameras (when it names one)
  std::vector<Eigen::Vector3d> camera_centers_in_world;  // one per dataset frame
  std::vector<Eigen::Vector3d> camera_ups_in_world;      // −y of each camera, in world
  mesh::UpAxis up;                   // estimated from the cameras (mesh::EstimateUpAxis)
  std::string units;                 // "mm", "m" or "unknown"
};

// The units of a dataset's world: its own when known, "mm" for a ROMI scan, else "unknown".
std::string DatasetUnits(const Dataset& dataset);

// Loads the model of `layout` (see ProjectModelOptions). Throws UserError naming the file for a
// missing or bad checkpoint, or (require_data) one that does not name its dataset.
ProjectModel LoadProjectModel(const ProjectLayout& layout, const ProjectModelOptions& options);

}  // namespace plantnerf::project
