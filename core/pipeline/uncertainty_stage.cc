#include "core/pipeline/uncertainty_stage.h"

#include <fmt/format.h>

#include "core/io/dataset.h"
#include "core/train/checkpoint.h"
#include "core/train/project.h"
#include "core/train/training_data.h"
#include "core/util/threads.h"

namespace plantnerf::pipeline {
namespace fs = std::filesystem;
namespace {

fs::path CheckpointOf(const fs::path& project, const UncertaintyStageOptions& options) {
  return options.checkpoint.empty() ? project / "model" / "checkpoint.bin" : options.checkpoint;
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
  return {{"checkpoint", checkpoint.string()}, {"output", output.string()}, {"views", views},
          {"all_views", all_views}, {"maps", maps.ToJson()}};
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
  train::TrainedModel trained = train::LoadTrainedModel(CheckpointOf(project, options), &pool);
  const train::TrainingData data =
      train::TrainingData::FromDataset(LoadDataset(trained.dataset), trained.data_options);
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
  return uncertainty::WriteUncertaintyMaps(trained.model, data, views, MapsDirOf(project, options),
                                           options.maps, &pool);
}

StageSpec MakeUncertaintyStage(const fs::path& project, const UncertaintyStageOptions& options) {
  const fs::path maps = MapsDirOf(project, options);
  return MakeStage("uncertainty", options, {CheckpointOf(project, options)},
                   {maps / "uncertainty.json"},
                   [project, options](const StageContext& context) {
                     return RunUncertaintyStage(project, options, context);
                   });
}

}  // namespace plantnerf::pipeline
