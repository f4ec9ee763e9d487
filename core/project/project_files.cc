#include "core/project/project_files.h"

#include <algorithm>

#include "core/io/dataset.h"
#include "core/util/check.h"
#include "core/util/file.h"

namespace plantnerf::project {
namespace fs = std::filesystem;

Json ReadModelConfig(const ProjectLayout& layout) { return ReadJsonFile(layout.ModelConfigFile()); }

std::optional<Json> TryReadModelConfig(const ProjectLayout& layout) {
  std::error_code ec;
  if (!fs::is_regular_file(layout.ModelConfigFile(), ec)) return std::nullopt;
  return ReadModelConfig(layout);
}

void WriteModelConfig(const fs::path& model_dir, const Json& config) {
  WriteJsonFile(ModelConfigFileIn(model_dir), config);
}

std::vector<MapsIndexView> MapsIndex::HeldoutViews() const {
  std::vector<MapsIndexView> out;
  for (const MapsIndexView& v : views) {
    if (v.heldout) out.push_back(v);
  }
  return out;
}

MapsIndex ReadMapsIndexIn(const fs::path& maps_dir) {
  const fs::path path = MapsIndexFileIn(maps_dir);
  MapsIndex index;
  index.json = ReadJsonFile(path);
  const std::string where = path.string();
  if (!index.json.is_object() || !index.json.contains("views") || !index.json["views"].is_array()) {
    throw UserError(where, "no \"views\" array", "", "the maps index plantnerf uncertainty writes");
  }
  for (const Json& v : index.json["views"]) {
    if (!v.is_object()) throw UserError(where + ": views", "a view is not an object", DescribeJson(v));
    MapsIndexView view;
    view.view = JsonGetOr<int>(v, "view", -1, where, "an integer");
    view.name = JsonGetOr<std::string>(v, "name", "", where, "a string");
    view.stem = JsonGetOr<std::string>(v, "stem", "", where, "a string");
    view.heldout = JsonGetOr<bool>(v, "heldout", false, where, "true or false");
    view.width = JsonGetOr<int64_t>(v, "width", 0, where, "an integer");
    view.height = JsonGetOr<int64_t>(v, "height", 0, where, "an integer");
    index.views.push_back(std::move(view));
  }
  return index;
}

MapsIndex ReadMapsIndex(const ProjectLayout& layout) { return ReadMapsIndexIn(layout.MapsDir()); }

void WriteMapsIndex(const fs::path& maps_dir, const Json& index) {
  WriteJsonFile(MapsIndexFileIn(maps_dir), index);
}

GroundTruthFinder::GroundTruthFinder(ProjectLayout layout) : layout_(std::move(layout)) {
  try {
    if (const auto config = TryReadModelConfig(layout_); config && config->contains("data")) {
      const Json& data = (*config)["data"];
      downscale_ = std::max(1, data.value("downscale", 1));
      dataset_ = data.value("dataset", std::string());
    }
  } catch (const std::exception&) {
    // No readable config: the project's own folders are all there is.
  }
}

void GroundTruthFinder::LoadDataset() {
  dataset_loaded_ = true;
  LoadDatasetOptions load;
  load.check_images_exist = false;
  load.check_image_size = false;
  std::vector<fs::path> sources;
  if (!dataset_.empty()) sources.push_back(dataset_);
  sources.push_back(layout_.PosesTransformsFile());
  sources.push_back(layout_.root() / "transforms.json");
  std::error_code ec;
  for (const fs::path& source : sources) {
    if (!fs::exists(source, ec) || DetectDatasetFormat(source).empty()) continue;
    try {
      const Dataset dataset = plantnerf::LoadDataset(source, load);
      for (const DatasetFrame& f : dataset.frames) {
        by_name_.emplace(f.name, f.image_path);
        by_stem_.emplace(fs::path(f.name).stem().string(), f.image_path);
      }
    } catch (const std::exception&) {
      // A dataset that does not load gives no ground truth; the next source may.
    }
  }
}

std::optional<GroundTruthImage> GroundTruthFinder::Find(const std::string& name) {
  if (name.empty()) return std::nullopt;
  std::error_code ec;
  const fs::path n(name);
  for (const fs::path& candidate :
       {layout_.PosesDir() / n, layout_.root() / n, layout_.FramesDir() / n.filename(),
        layout_.root() / "images" / n.filename()}) {
    if (fs::is_regular_file(candidate, ec)) return GroundTruthImage{candidate.lexically_normal(), downscale_};
  }
  if (!dataset_loaded_) LoadDataset();
  for (const auto* table : {&by_name_, &by_stem_}) {
    const std::string key = table == &by_name_ ? name : n.stem().string();
    const auto it = table->find(key);
    if (it != table->end() && fs::is_regular_file(it->second, ec)) {
      return GroundTruthImage{it->second, downscale_};
    }
  }
  return std::nullopt;
}

}  // namespace plantnerf::project
