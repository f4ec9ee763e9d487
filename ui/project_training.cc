#include "ui/project_training.h"

#include <fmt/format.h>

#include <system_error>

#include "core/pipeline/record_file.h"
#include "core/pipeline/runner.h"
#include "core/project/project_files.h"
#include "core/util/check.h"
#include "core/util/json.h"

namespace plantnerf::ui {
namespace fs = std::filesystem;
namespace {

bool Exists(const fs::path& p) {
  std::error_code ec;
  return fs::exists(p, ec);
}

// project.json's train-stage options (TrainStageOptions::ToJson). False when there are none.
bool FromRecord(const fs::path& project, pipeline::TrainStageOptions* o) {
  const fs::path path = pipeline::ProjectRecordPath(project);
  if (!Exists(path)) return false;
  const pipeline::RecordFile record(path);
  const Json* stage = record.Stage("train");
  if (!stage || !stage->contains("options")) return false;
  *o = pipeline::TrainStageOptions::FromJson(stage->at("options"),
                                             path.string() + ": stages.train.options");
  const pipeline::TrainStageOptions defaults;  // iterations and budget are the new run's own
  o->iterations = defaults.iterations;
  o->time_budget_s = defaults.time_budget_s;
  // A path recorded relative (a project or batch folder that can move) is relative to the project.
  if (!o->input.empty() && o->input.is_relative()) o->input = (project / o->input).lexically_normal();
  // Only a dataset the stage read directly (no poses/ of its own) that is still there.
  if (!o->input.empty() && (Exists(project / "poses") || !Exists(o->input))) o->input.clear();
  return true;
}

// model/config.json: preset, background, data options. False when there is none.
bool FromModelConfig(const fs::path& project, pipeline::TrainStageOptions* o) {
  const project::ProjectLayout layout(project);
  const fs::path path = layout.ModelConfigFile();
  const auto read = project::TryReadModelConfig(layout);
  if (!read) return false;
  const Json& config = *read;
  const std::string context = path.string();
  if (!config.is_object()) throw UserError(context, "not a JSON object", DescribeJson(config), "a config");
  const Json training = config.value("training", Json::object());
  o->preset = JsonGetOr<std::string>(training, "preset", o->preset, context + ": training",
                                     "a preset name");
  o->UpdateBackgroundFromJson(training, context + ": training");
  if (config.contains("data")) o->UpdateDataOptionsFromJson(config["data"], context + ": data");
  return true;
}

}  // namespace

pipeline::TrainStageOptions RecordedTrainStageOptions(const fs::path& project, std::string* source) {
  pipeline::TrainStageOptions o;
  if (source) source->clear();
  if (project.empty()) return o;
  if (FromRecord(project, &o)) {
    if (source) *source = pipeline::ProjectRecordPath(project).string();
  } else if (FromModelConfig(project, &o)) {
    if (source) *source = project::ProjectLayout(project).ModelConfigFile().string();
  }
  return o;
}

pipeline::TrainStageOptions LiveStageOptions(const fs::path& project,
                                             const LiveTrainingOptions& live, std::string* source) {
  pipeline::TrainStageOptions o = RecordedTrainStageOptions(project, source);
  if (!live.preset.empty() && live.preset != o.preset) {
    o.preset = live.preset;
    o.learning_rate = 0.0;
    o.batch_rays = 0;
  }
  o.iterations = live.iterations;
  o.time_budget_s = live.time_budget_s;
  if (live.downscale > 0) o.downscale = live.downscale;
  if (live.holdout_every >= 0) o.holdout_every = live.holdout_every;
  if (!live.background.empty()) o.background = live.background;
  return o;
}

std::string TrainDataFlags(const pipeline::TrainStageOptions& o) {
  const pipeline::TrainStageOptions defaults;
  std::string flags;
  if (o.background.size() == 3) {
    flags += fmt::format(" --background {},{},{}", o.background[0], o.background[1],
                         o.background[2]);
  }
  if (o.downscale != defaults.downscale) flags += fmt::format(" --downscale {}", o.downscale);
  if (o.holdout_every != defaults.holdout_every)
    flags += fmt::format(" --holdout-every {}", o.holdout_every);
  if (o.max_frames != defaults.max_frames) flags += fmt::format(" --max-frames {}", o.max_frames);
  return flags;
}

}  // namespace plantnerf::ui
