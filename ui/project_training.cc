#include "ui/project_training.h"

#include <fmt/format.h>

#include <system_error>

#include "core/pipeline/record_file.h"
#include "core/pipeline/runner.h"
#include "core/util/check.h"
#include "core/util/json.h"

namespace plantnerf::ui {
namespace fs = std::filesystem;
namespace {

bool Exists(const fs::path& p) {
  std::error_code ec;
  return fs::exists(p, ec);
}

// The background of a "training" section or overrides object ({"background": [r, g, b]}).
void TakeBackground(const Json& section, const std::string& context,
                    pipeline::TrainStageOptions* o) {
  if (!section.contains("background")) return;
  const Json& b = section["background"];
  if (!b.is_array() || b.size() != 3) {
    throw UserError(context, "\"background\" is not [r, g, b]", DescribeJson(b),
                    "three numbers in [0, 1]");
  }
  o->background.clear();
  for (const Json& c : b) {
    if (!c.is_number()) {
      throw UserError(context, "\"background\" is not [r, g, b]", DescribeJson(b),
                      "three numbers in [0, 1]");
    }
    o->background.push_back(c.get<double>());
  }
}

// The data options of a project.json record or a config's "data" section.
void TakeDataOptions(const Json& j, const std::string& context, pipeline::TrainStageOptions* o) {
  o->downscale = JsonGetOr<int>(j, "downscale", o->downscale, context, "an integer");
  o->holdout_every = JsonGetOr<int>(j, "holdout_every", o->holdout_every, context, "an integer");
  o->max_frames = JsonGetOr<int>(j, "max_frames", o->max_frames, context, "an integer");
}

// project.json's train-stage options (TrainStageOptions::ToJson). False when there are none.
bool FromRecord(const fs::path& project, pipeline::TrainStageOptions* o) {
  const fs::path path = pipeline::ProjectRecordPath(project);
  if (!Exists(path)) return false;
  const pipeline::RecordFile record(path);
  const Json* stage = record.Stage("train");
  if (!stage || !stage->contains("options")) return false;
  const Json& options = (*stage)["options"];
  const std::string context = path.string() + ": stages.train.options";
  TakeDataOptions(options, context, o);
  const std::string input = JsonGetOr<std::string>(options, "input", "", context, "a path");
  // A dataset the stage read directly (no poses/ of its own), when it is still there.
  if (!input.empty() && !Exists(project / "poses") && Exists(input)) o->input = input;
  const Json overrides = options.value("overrides", Json::object());
  const std::string octx = context + ".overrides";
  o->preset = JsonGetOr<std::string>(overrides, "preset", o->preset, octx, "a preset name");
  o->learning_rate = JsonGetOr<double>(overrides, "learning_rate", 0.0, octx, "a number");
  o->batch_rays = JsonGetOr<int>(overrides, "batch_rays", 0, octx, "an integer");
  if (overrides.contains("seed")) {
    o->seed = static_cast<int64_t>(JsonGet<uint64_t>(overrides, "seed", octx, "an integer"));
  }
  o->loss = JsonGetOr<std::string>(overrides, "loss", "", octx, "nll, beta_nll or mse");
  o->early_stop = JsonGetOr<bool>(overrides, "early_stop", true, octx, "true or false");
  TakeBackground(overrides, octx, o);
  return true;
}

// model/config.json: preset, background, data options. False when there is none.
bool FromModelConfig(const fs::path& project, pipeline::TrainStageOptions* o) {
  const fs::path path = project / "model" / "config.json";
  if (!Exists(path)) return false;
  const Json config = ReadJsonFile(path);
  const std::string context = path.string();
  if (!config.is_object()) throw UserError(context, "not a JSON object", DescribeJson(config), "a config");
  const Json training = config.value("training", Json::object());
  o->preset = JsonGetOr<std::string>(training, "preset", o->preset, context + ": training",
                                     "a preset name");
  TakeBackground(training, context + ": training", o);
  if (config.contains("data")) TakeDataOptions(config["data"], context + ": data", o);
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
    if (source) *source = (project / "model" / "config.json").string();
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
