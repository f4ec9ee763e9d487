#include "core/model/model_loading.h"

#include "core/util/check.h"

namespace plantnerf::model {
namespace fs = std::filesystem;

Json DataSectionJson(const fs::path& dataset, const TrainingDataOptions& options) {
  Json j{{"dataset", fs::absolute(dataset).lexically_normal().string()},
         {"downscale", options.downscale},
         {"holdout_every", options.holdout_every},
         {"max_frames", options.max_frames},
         {"bounds_margin", options.bounds_margin}};
  if (options.background_image) j["background_image"] = true;  // older configs stay as they were
  return j;
}

TrainingDataOptions DataOptionsFromJson(const Json& data, fs::path* dataset) {
  const std::string ctx = "config: data";
  TrainingDataOptions o;
  *dataset = JsonGet<std::string>(data, "dataset", ctx, "the dataset path");
  o.downscale = JsonGetOr<int>(data, "downscale", 1, ctx, "an integer");
  o.holdout_every = JsonGetOr<int>(data, "holdout_every", 8, ctx, "an integer");
  o.max_frames = JsonGetOr<int>(data, "max_frames", 0, ctx, "an integer");
  o.bounds_margin = JsonGetOr<double>(data, "bounds_margin", 0.1, ctx, "a number");
  o.background_image = JsonGetOr<bool>(data, "background_image", false, ctx, "true or false");
  return o;
}

TrainedModel LoadTrainedModel(const fs::path& checkpoint_path, ThreadPool* pool,
                              bool require_data) {
  TrainedModel trained;
  trained.model = ModelFromCheckpoint(ReadCheckpoint(checkpoint_path));
  trained.model.field->SetThreadPool(pool);
  if (trained.model.coarse_field) trained.model.coarse_field->SetThreadPool(pool);
  trained.has_data = trained.model.config.contains("data");
  if (!trained.has_data) {
    if (require_data) {
      throw UserError(checkpoint_path.string(),
                      "the checkpoint does not say which dataset it was trained on");
    }
    return trained;
  }
  trained.data_options = DataOptionsFromJson(trained.model.config["data"], &trained.dataset);
  for (int c = 0; c < 3; ++c) trained.data_options.background[c] = trained.model.background[c];
  return trained;
}

}  // namespace plantnerf::model
