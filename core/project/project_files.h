// Typed readers and writers of a project's files (paths from ProjectLayout): the model config,
// the maps index, and the ground-truth image of a view.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/project/layout.h"
#include "core/util/json.h"

namespace plantnerf::project {

// model/config.json (the resolved training config). Throws UserError naming the file when it is
// missing or not JSON.
Json ReadModelConfig(const ProjectLayout& layout);
// The same, or nullopt when the file does not exist (a project not trained yet).
std::optional<Json> TryReadModelConfig(const ProjectLayout& layout);
// Writes `config` to model/config.json of a model folder, atomically.
void WriteModelConfig(const std::filesystem::path& model_dir, const Json& config);

// One view of the maps index (maps/uncertainty.json "views").
struct MapsIndexView {
  int view = -1;           // index into the training data's views
  std::string name;        // frame name
  std::string stem;        // file stem in the maps folder
  bool heldout = false;    // a held-out view
  int64_t width = 0;       // map size in pixels
  int64_t height = 0;
};

// The maps index: which views were rendered, plus the whole JSON (options, summary).
struct MapsIndex {
  std::vector<MapsIndexView> views;
  Json json;
  // The held-out views, in file order (the order of the residual file's rays).
  std::vector<MapsIndexView> HeldoutViews() const;
};

// Reads maps/uncertainty.json of a project (or of `maps_dir`). Throws UserError naming the file
// and the key for a missing file, bad JSON or a view without its fields.
MapsIndex ReadMapsIndex(const ProjectLayout& layout);
MapsIndex ReadMapsIndexIn(const std::filesystem::path& maps_dir);
// Writes `index` to `maps_dir`/uncertainty.json, atomically.
void WriteMapsIndex(const std::filesystem::path& maps_dir, const Json& index);

// The ground-truth image of a rendered view, and the factor the training images were reduced by.
struct GroundTruthImage {
  std::filesystem::path path;  // the photograph
  int downscale = 1;           // model/config.json data.downscale (maps are this much smaller)
};

// Finds the photograph of a view by its frame name, with one set of rules for every caller
// (eval, the viewer): the name as a path below poses/ or the project, its file name in frames/ or
// images/, a frame of the trained dataset's (or the project's) transforms.json with the same
// stem, and the trained dataset's frame of that name. The dataset is read once, when first needed.
class GroundTruthFinder {
 public:
  explicit GroundTruthFinder(ProjectLayout layout);
  // The image of frame `name`, or nullopt when none exists.
  std::optional<GroundTruthImage> Find(const std::string& name);

 private:
  void LoadDataset();
  ProjectLayout layout_;
  int downscale_ = 1;
  std::filesystem::path dataset_;  // config data.dataset (may be empty)
  bool dataset_loaded_ = false;
  std::map<std::string, std::filesystem::path> by_name_;  // frame name → image
  std::map<std::string, std::filesystem::path> by_stem_;  // file stem → image
};

}  // namespace plantnerf::project
