#include "core/pipeline/uncertainty_stage.h"

#include <fmt/format.h>

#include "core/io/dataset.h"
#include "core/model/model_loading.h"
#include "core/synth/region_rays.h"
#include "core/model/checkpoint.h"
#include "core/project/layout.h"
#include "core/model/training_data.h"
#include "core/util/logging.h"
#include "core/util/threads.h"

namespace plantnerf::pipeline {
namespace fs = std::filesystem;
namespace {

fs::path CheckpointOf(const fs::path& project, const UncertaintyStageOptions& options) {
  return options.checkpoint.empty() ? project::ProjectLayout(project).CheckpointFile() : options.checkpoint;
}

fs::path MapsDirOf(const fs::path& project, const UncertaintyStageOptions& options) {
  return options.output.empty() ? project / "maps" : options.output;
}

}  // namespace

bool UncertaintyStageOptions::IsValid(std::string* error) const {
  for (int v : views) {
    if (v < 0) {
      if (error) *error = fmt::format("--view {} must be ≥ 0", v);
      return false;
    }
  }
  return maps.IsValid(error);
}

Json UncertaintyStageOptions::ToJson() const {
  Json j = {{"checkpoint", checkpoint.string()}, {"output", output.string()}, {"views", views},
            {"all_views", all_views}, {"maps", maps.ToJson()}};
  // Only when set, so that projects made before the option existed stay up to date.
  if (!regions_mesh.empty()) j["regions_mesh"] = regions_mesh.string();
  return j;
}

fs::path FindRegionMesh(const fs::path& dataset_root) {
  std::error_code ec;
  if (fs::is_regular_file(dataset_root / "gt_mesh.ply", ec)) return dataset_root / "gt_mesh.ply";
  const fs::path summary = dataset_root / "pose_summary.json";
  if (!fs::is_regular_file(summary, ec)) return {};
  try {
    const Json j = ReadJsonFile(summary);
    if (j.value("method", std::string()) != "import" || !j.contains("imported_from") ||
        !j["imported_from"].is_string()) {
      return {};
    }
    fs::path from = j["imported_from"].get<std::string>();
    if (fs::is_regular_file(from, ec)) from = from.parent_path();
    if (fs::is_regular_file(from / "gt_mesh.ply", ec)) return from / "gt_mesh.ply";
  } catch (const std::exception&) {
    return {};  // an unreadable pose summary only means: no labels
  }
  return {};
}

uncertainty::MapsSummary RunUncertaintyStage(const fs::path& project,
                                             const UncertaintyStageOptions& options,
                                             const StageContext& context) {
  std::string error;
  for (int v : options.views) {
    if (v < 0) throw UserError("--view", "view index must be ≥ 0", std::to_string(v), "an index over all frames");
  }
  if (!options.IsValid(&error)) {
    throw UserError("--K", error, std::to_string(options.maps.mc.passes), "K ≥ 2");
  }
  ThreadPool pool(context.num_threads);
  model::TrainedModel trained = model::LoadTrainedModel(CheckpointOf(project, options), &pool);
  const Dataset dataset = LoadDataset(trained.dataset);
  const model::TrainingData data = model::TrainingData::FromDataset(dataset, trained.data_options);
  std::vector<int> views = options.views;
  if (options.all_views) {
    views.clear();
    for (int v = 0; v < static_cast<int>(data.views().size()); ++v) views.push_back(v);
  } else if (views.empty()) {
    views = data.heldout_views();
    if (views.empty()) {
      throw UserError("uncertainty", "the model has no held-out views", "", "--view K or --all");
    }
  }
  const fs::path mesh_path =
      options.regions_mesh.empty() ? FindRegionMesh(dataset.root) : options.regions_mesh;
  uncertainty::RayRegionFn regions;
  std::shared_ptr<synth::RegionRayLabeler> labeler;
  if (!mesh_path.empty() && options.maps.write_residuals) {
    try {
      labeler = std::make_shared<synth::RegionRayLabeler>(synth::RegionRayLabeler::FromPly(mesh_path));
    } catch (const UserError& e) {
      if (!options.regions_mesh.empty()) throw;  // asked for: an error; found: only a warning
      LogWarning("uncertainty: no region labels ({})", e.what());
    }
  }
  if (labeler) {
    regions = [labeler](int, const model::RayBatch& rays) {
      return labeler->Label(rays.origins.data(), rays.directions.data(), rays.size());
    };
  }
  return uncertainty::WriteUncertaintyMaps(trained.model, data, views, MapsDirOf(project, options),
                                           options.maps, &pool, regions);
}

StageSpec MakeUncertaintyStage(const fs::path& project, const UncertaintyStageOptions& options) {
  const fs::path maps = MapsDirOf(project, options);
  return MakeStage("uncertainty", options, {CheckpointOf(project, options)},
                   {project::MapsIndexFileIn(maps)},
                   [project, options](const StageContext& context) {
                     return RunUncertaintyStage(project, options, context);
                   });
}

}  // namespace plantnerf::pipeline
