#include "core/pipeline/train_stage.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>
#include <set>

#include <fmt/format.h>

#include "core/eval/image_metrics.h"
#include "core/field/field_backend.h"
#include "core/io/dataset.h"
#include "core/io/mask_io.h"
#include "core/model/background_estimate.h"
#include "core/model/model_loading.h"
#include "core/train/losses.h"
#include "core/train/presets.h"
#include "core/train/trainer.h"
#include "core/util/file.h"
#include "core/util/logging.h"

namespace plantnerf::pipeline {
namespace fs = std::filesystem;
namespace {

// One progress line of the trainer.
std::string IterationLine(const train::IterationInfo& info) {
  const std::string heldout =
      std::isfinite(info.heldout_psnr) ? fmt::format("{:.2f} dB", info.heldout_psnr) : "-";
  return fmt::format(
      "step {:>6}/{}  {:6.1f} it/s  {:6.3f} M samples/s  {:5.1f} samples/ray  loss {:8.4f}  "
      "train {:5.2f} dB  held-out {}  occupancy {:4.1f} %  {:5.0f} s",
      info.step, info.total_steps, info.iterations_per_second, info.samples_per_second * 1e-6,
      info.samples_per_ray, info.loss, info.train_psnr, heldout, 100.0 * info.occupied_fraction,
      info.elapsed_s);
}

train::TrainOptions ResolvedTrainOptions(const Json& preset, const TrainStageOptions& options,
                                         int num_threads) {
  train::TrainOptions resolved;
  resolved.UpdateFromJson(preset.value("training", Json::object()), options.preset + ": training");
  resolved.UpdateFromJson(options.Overrides(num_threads), "command line");
  return resolved;
}

// Throws the UserError of a bad value of `key`: the value found and what was expected.
[[noreturn]] void ThrowBadValue(const std::string& context, const std::string& key, const Json& value,
                                const std::string& expected) {
  throw UserError(context, "key \"" + key + "\" has a bad value", DescribeJson(value), expected);
}

// j[key], or null when it is absent or null (such keys keep the defaults).
const Json* Present(const Json& j, const std::string& key) {
  const auto it = j.find(key);
  return it == j.end() || it->is_null() ? nullptr : &*it;
}

// The integer in [min, max] (min ≥ 0) at j[key]; `fallback` when absent.
int64_t IntegerOr(const Json& j, const std::string& key, int64_t fallback, int64_t min,
                  const std::string& context, int64_t max = std::numeric_limits<int>::max()) {
  const Json* v = Present(j, key);
  if (!v) return fallback;
  if (!v->is_number_integer() || (!v->is_number_unsigned() && v->get<int64_t>() < min)) {
    ThrowBadValue(context, key, *v, fmt::format("an integer ≥ {}", min));
  }
  if (v->get<uint64_t>() > static_cast<uint64_t>(max)) {  // v ≥ min ≥ 0 here
    ThrowBadValue(context, key, *v, fmt::format("an integer in [{}, {}]", min, max));
  }
  return v->get<int64_t>();
}

// The finite number ≥ 0 at j[key]; `fallback` when absent.
double NonNegativeOr(const Json& j, const std::string& key, double fallback, const std::string& context) {
  const Json* v = Present(j, key);
  if (!v) return fallback;
  if (!v->is_number() || !(v->get<double>() >= 0) || !std::isfinite(v->get<double>())) {
    ThrowBadValue(context, key, *v, "a finite number ≥ 0");
  }
  return v->get<double>();
}

// The keys of a record's "overrides" that TrainStageOptions keeps in fields of its own; the rest
// go to TrainStageOptions::training.
const std::set<std::string> kRecordedOverrideKeys = {
    "preset", "iterations", "time_budget_s", "learning_rate", "batch_rays", "seed",
    "loss",   "early_stop", "background",    "threads"};
// The model files one run writes, and where the previous model's copy is kept while a run goes
// on (each file F.ext of model/ as F.prev.ext).
struct ModelFile {
  fs::path path, prev;
};
std::vector<ModelFile> ModelFiles(const project::ProjectPaths& paths) {
  std::vector<ModelFile> files;
  for (const fs::path& p : {paths.checkpoint, paths.config, paths.summary, paths.log}) {
    files.push_back({p, p.parent_path() / (p.stem().string() + ".prev" + p.extension().string())});
  }
  return files;
}

// Keeps the model in model/ as *.prev.* (hard links: no copy; the trainer's atomic renames then
// leave them alone) unless a kept model is already there (the last model that finished, while a
// newer run has not finished). Returns true when a previous model is kept.
bool KeepPreviousModel(const project::ProjectPaths& paths) {
  const std::vector<ModelFile> files = ModelFiles(paths);
  std::error_code ec;
  if (fs::exists(files[0].prev, ec)) return true;
  if (!fs::is_regular_file(files[0].path, ec)) return false;
  for (const ModelFile& f : files) {
    fs::remove(f.prev, ec);
    if (!fs::is_regular_file(f.path, ec)) continue;
    fs::create_hard_link(f.path, f.prev, ec);
    if (ec) fs::copy_file(f.path, f.prev, fs::copy_options::overwrite_existing, ec);
    if (ec) {
      throw UserError(f.prev.string(), "cannot keep the previous model: " + ec.message());
    }
  }
  return true;
}

// Puts the kept model back (a diverged run), or drops it (a finished run).
void RestorePreviousModel(const project::ProjectPaths& paths) {
  for (const ModelFile& f : ModelFiles(paths)) {
    std::error_code ec;
    if (fs::exists(f.prev, ec)) {
      fs::rename(f.prev, f.path, ec);
      if (ec) throw UserError(f.path.string(), "cannot restore the previous model: " + ec.message());
    } else {
      fs::remove(f.path, ec);  // written by the failed run only
    }
  }
}
void DropPreviousModel(const project::ProjectPaths& paths) {
  for (const ModelFile& f : ModelFiles(paths)) {
    std::error_code ec;
    fs::remove(f.prev, ec);
  }
}

// Throws UserError when `j` (read as `context`) is not a JSON object.
void RequireObject(const Json& j, const std::string& context) {
  if (!j.is_object()) throw UserError(context, "not a JSON object", DescribeJson(j), "an object");
}

}  // namespace

bool TrainStageOptions::IsValid(std::string* error) const {
  if (preset.empty()) return FailValidation(error, "--preset is empty (expected fast, balanced, paper or a .json path)");
  if (iterations < 0) return FailValidation(error, fmt::format("--iters {} must be ≥ 0", iterations));
  if (!(time_budget_s >= 0) || !std::isfinite(time_budget_s)) {
    return FailValidation(error, fmt::format("--time-budget {} s must be ≥ 0", time_budget_s));
  }
  if (!background.empty() && background.size() != 3) {
    return FailValidation(error, fmt::format("--background has {} values, expected r,g,b", background.size()));
  }
  for (double c : background) {
    if (!(c >= 0 && c <= 1)) return FailValidation(error, fmt::format("--background value {} not in [0, 1]", c));
  }
  if (downscale < 0 || downscale > 64) {
    return FailValidation(error, fmt::format("--downscale {} is out of range (expected 1 to 64, or 0: automatic)", downscale));
  }
  if (!(learning_rate >= 0) || !std::isfinite(learning_rate) || learning_rate > 10) {
    return FailValidation(error, fmt::format("--lr {} is out of range (expected a number > 0 and ≤ 10; "
                                             "0: the preset's)", learning_rate));
  }
  if (batch_rays < 0 || batch_rays > (1 << 22)) {
    return FailValidation(error, fmt::format("--batch {} is out of range (expected 1 to {}; 0: the "
                                             "preset's)", batch_rays, 1 << 22));
  }
  if (holdout_every < 0) return FailValidation(error, fmt::format("--holdout-every {} must be ≥ 0", holdout_every));
  if (max_frames < 0) return FailValidation(error, fmt::format("--max-frames {} must be ≥ 0", max_frames));
  if (!(checkpoint_minutes >= 0) || !std::isfinite(checkpoint_minutes)) {
    return FailValidation(error, fmt::format("--checkpoint-minutes {} must be ≥ 0", checkpoint_minutes));
  }
  if (!training.is_object()) return FailValidation(error, "training overrides must be a JSON object");
  try {
    train::TrainOptions scratch;
    scratch.UpdateFromJson(training, "training overrides");
  } catch (const UserError& e) {
    return FailValidation(error, e.what());
  }
  return true;
}

Json TrainStageOptions::ToJson() const {
  return {{"input", input.empty() ? std::string() : fs::absolute(input).lexically_normal().string()},
          {"overrides", Overrides(0)},
          {"downscale", downscale},
          {"holdout_every", holdout_every},
          {"max_frames", max_frames}};
}

TrainStageOptions TrainStageOptions::FromJson(const Json& record, const std::string& context) {
  RequireObject(record, context);
  TrainStageOptions o;
  o.input = JsonGetOr<std::string>(record, "input", "", context, "a path");
  o.UpdateDataOptionsFromJson(record, context);
  if (const Json* overrides = Present(record, "overrides")) {
    const Json& v = *overrides;
    const std::string ctx = context + ": overrides";
    RequireObject(v, ctx);
    o.preset = JsonGetOr(v, "preset", o.preset, ctx, "a preset name or a .json path");
    if (o.preset.empty()) ThrowBadValue(ctx, "preset", v.at("preset"), "a preset name or a .json path");
    o.iterations = IntegerOr(v, "iterations", o.iterations, 0, ctx, std::numeric_limits<int64_t>::max());
    o.time_budget_s = NonNegativeOr(v, "time_budget_s", o.time_budget_s, ctx);
    o.learning_rate = NonNegativeOr(v, "learning_rate", o.learning_rate, ctx);
    o.batch_rays = static_cast<int>(IntegerOr(v, "batch_rays", o.batch_rays, 0, ctx));
    o.seed = IntegerOr(v, "seed", o.seed, 0, ctx, std::numeric_limits<int64_t>::max());
    o.loss = JsonGetOr(v, "loss", o.loss, ctx, "nll, beta_nll or mse");
    if (!o.loss.empty() && !train::LossKindFromName(o.loss)) {
      ThrowBadValue(ctx, "loss", v.at("loss"), "nll, beta_nll or mse");
    }
    o.early_stop = JsonGetOr(v, "early_stop", o.early_stop, ctx, "true or false");
    o.UpdateBackgroundFromJson(v, ctx);
    for (auto it = v.begin(); it != v.end(); ++it) {
      // Further training options; keys of no TrainOptions (a newer version's) keep the defaults.
      if (!kRecordedOverrideKeys.contains(it.key()) && train::TrainOptions::Table().Find(it.key())) {
        o.training[it.key()] = it.value();
      }
    }
  }
  std::string error;  // a safety net: every rule of IsValid is checked per key above
  if (!o.IsValid(&error)) throw UserError(context, error);
  return o;
}

void TrainStageOptions::UpdateDataOptionsFromJson(const Json& j, const std::string& context) {
  RequireObject(j, context);
  downscale = static_cast<int>(IntegerOr(j, "downscale", downscale, 0, context));
  holdout_every = static_cast<int>(IntegerOr(j, "holdout_every", holdout_every, 0, context));
  max_frames = static_cast<int>(IntegerOr(j, "max_frames", max_frames, 0, context));
}

void TrainStageOptions::UpdateBackgroundFromJson(const Json& section, const std::string& context) {
  RequireObject(section, context);
  const Json* b = Present(section, "background");
  if (!b) return;
  const std::string expected = "[r, g, b], three numbers in [0, 1]";
  if (!b->is_array() || b->size() != 3) ThrowBadValue(context, "background", *b, expected);
  std::vector<double> rgb;
  for (const Json& c : *b) {
    if (!c.is_number() || !(c.get<double>() >= 0 && c.get<double>() <= 1)) {
      ThrowBadValue(context, "background", c, expected);
    }
    rgb.push_back(c.get<double>());
  }
  background = rgb;
}

Json TrainStageOptions::Overrides(int num_threads) const {
  Json o = Json::object();
  o["preset"] = preset;
  if (iterations > 0) o["iterations"] = iterations;
  if (time_budget_s > 0) o["time_budget_s"] = time_budget_s;
  if (learning_rate > 0) o["learning_rate"] = learning_rate;
  if (batch_rays > 0) o["batch_rays"] = batch_rays;
  if (seed >= 0) o["seed"] = static_cast<uint64_t>(seed);
  if (!loss.empty()) o["loss"] = loss;
  if (!early_stop) o["early_stop"] = false;
  if (!background.empty()) o["background"] = background;
  for (auto it = training.begin(); it != training.end(); ++it) o[it.key()] = it.value();
  o["threads"] = num_threads;
  return o;
}

std::vector<double> ParseBackground(const std::string& text, const std::string& option) {
  std::vector<double> rgb;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t comma = std::min(text.find(',', start), text.size());
    try {
      rgb.push_back(std::stod(text.substr(start, comma - start)));
    } catch (const std::exception&) {
      rgb.clear();
      break;
    }
    start = comma + 1;
  }
  if (rgb.size() != 3) throw UserError(option, "not a colour", text, "r,g,b in [0, 1], e.g. 1,1,1");
  return rgb;
}

Json PresetConfig(const TrainStageOptions& options, int num_threads) {
  Json config = train::LoadPreset(options.preset);
  config["training"] = ResolvedTrainOptions(config, options, num_threads).ToJson();
  return config;
}

int AutoDownscale(int max_image_side, double time_budget_s) {
  const int target = time_budget_s > 0 && time_budget_s < 600 ? 480 : 640;
  return std::clamp((max_image_side + target - 1) / target, 1, 64);
}

PreparedTraining PrepareTraining(const fs::path& project, const TrainStageOptions& options,
                                 int num_threads) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("train", error);
  const fs::path input = options.input.empty() ? project : options.input;
  if (input.empty()) throw UserError("train", "no project or dataset given", "", "plantnerf train <project>");
  PreparedTraining prepared;
  prepared.paths = project::ResolveProject(input, options.input.empty() ? fs::path() : project);
  const Json preset = train::LoadPreset(options.preset);
  // Options that shape the data come from the preset and the CLI too.
  const train::TrainOptions resolved = ResolvedTrainOptions(preset, options, num_threads);
  model::TrainingDataOptions data_options;
  data_options.downscale = options.downscale;
  data_options.holdout_every = options.holdout_every;
  data_options.max_frames = options.max_frames;
  data_options.bounds_margin = resolved.bounds_margin;
  for (int c = 0; c < 3; ++c) data_options.background[c] = resolved.background[c];
  Dataset dataset = LoadDataset(prepared.paths.dataset);
  // The project's masks (the masks stage's choice, given or automatic) decide the plant pixels
  // of the held-out scores.
  if (fs::exists(prepared.paths.layout.MasksIndexFile())) {
    const int attached = AttachMaskFolder(&dataset, prepared.paths.layout.MasksDir(), /*overwrite=*/true);
    LogInfo("train: plant masks of {} of {} frames from {}", attached, dataset.frames.size(),
            prepared.paths.layout.MasksDir().string());
  }
  if (data_options.downscale == 0) {
    int side = 0;
    for (const Camera& camera : dataset.cameras) side = std::max({side, camera.width, camera.height});
    data_options.downscale = AutoDownscale(side, options.time_budget_s);
    LogInfo("train: downscale {} picked for {} px images (training at ≤ {} px; --downscale 1 "
            "trains at full resolution)",
            data_options.downscale, side, (side + data_options.downscale - 1) / data_options.downscale);
  }
  LogInfo("loading {} frames from {} (downscale {})", dataset.frames.size(),
          prepared.paths.dataset.string(), data_options.downscale);
  Json overrides = options.Overrides(num_threads);
  const bool preset_sets_background =
      preset.contains("training") && preset["training"].is_object() && preset["training"].contains("background");
  // Neither the user nor the preset chose one colour: with masks, each pixel's own background
  // (the median of the masked-out training pixels there) is behind the scene.
  data_options.background_image = !overrides.contains("background") && !preset_sets_background;
  prepared.data = std::make_unique<model::TrainingData>(model::TrainingData::FromDataset(dataset, data_options));
  if (!overrides.contains("background") && !preset_sets_background) {
    // Neither the user nor the preset chose: the colour behind the plant in these images.
    const model::BackgroundEstimate background = model::EstimateBackground(*prepared.data);
    if (background.pixels > 0) {
      overrides["background"] = Json::array({background.rgb[0], background.rgb[1], background.rgb[2]});
      LogInfo("train: {} (--background sets it)", background.Describe());
    }
  }
  try {
    prepared.config = train::ResolveRunConfig(preset, overrides, *prepared.data);
  } catch (const UserError& e) {
    // Name the preset file the user gave (a child preset carries its parent's "name").
    if (options.preset.find(".json") == std::string::npos) throw;
    throw UserError("--preset " + options.preset, e.what());
  }
  prepared.config["data"] = model::DataSectionJson(prepared.paths.dataset, data_options);
  return prepared;
}

train::SsimFunction HeldoutSsimFunction() {
  // core/train takes SSIM as a function (it does not depend on core/eval).
  return [](const float* a, const float* b, int w, int h) {
    const size_t n = static_cast<size_t>(w) * h * 3;
    return eval::Ssim({{a, n}, w, h, 3}, {{b, n}, w, h, 3});
  };
}

Json TrainStageSummary::ToJson() const {
  Json j = train.ToJson();
  j["checkpoint"] = checkpoint.string();
  j["preset"] = preset;
  j["resumed"] = resumed;
  if (device != "cpu") j["device"] = device;  // absent: the CPU (outputs of CPU runs unchanged)
  if (previous_model_kept) j["previous_model_kept"] = true;
  return j;
}

std::string TrainStageSummary::BriefReport() const {
  return train.BriefReport() + (previous_model_kept ? "\nModel kept (the previous one): "
                                                    : "\nModel written to ") +
         checkpoint.string();
}

TrainStageSummary RunTrainStage(const fs::path& project, const TrainStageOptions& options,
                                const StageContext& context) {
  TrainStageOptions run_options = options;
  // A resumed run gets what is left of the time budget (active seconds at the last checkpoint).
  // (A hand-edited project.json may hold anything here: only a finite number > 0 counts.)
  const Json& progress = context.previous_progress;
  const Json* recorded = progress.is_object() ? Present(progress, "active_s") : nullptr;
  const double recorded_s = recorded && recorded->is_number() ? recorded->get<double>() : 0.0;
  const double previous_active_s = std::isfinite(recorded_s) && recorded_s > 0 ? recorded_s : 0.0;
  const bool may_resume = options.resume != TrainResume::kNever;
  if (may_resume && options.time_budget_s > 0 && previous_active_s > 0) {
    run_options.time_budget_s = std::max(1e-3, options.time_budget_s - previous_active_s);
  }
  PreparedTraining prepared = PrepareTraining(project, run_options, context.num_threads);
  const project::ProjectPaths& paths = prepared.paths;
  const model::TrainingData& data = *prepared.data;
  train::Trainer trainer(prepared.config, &data);
  trainer.SetSsimFunction(HeldoutSsimFunction());  // held-out SSIM in the summary
  trainer.SetCheckpointPath(paths.checkpoint);
  trainer.SetCheckpointSeconds(options.checkpoint_minutes * 60.0);
  trainer.SetLogPath(paths.log);
  TrainStageSummary summary;
  if (options.resume == TrainResume::kRequired && !fs::exists(paths.checkpoint)) {
    throw UserError(paths.checkpoint.string(), "--resume: no checkpoint to resume from");
  }
  if (may_resume && fs::exists(paths.checkpoint)) {
    trainer.LoadCheckpoint(paths.checkpoint);
    summary.resumed = true;
    LogInfo("resuming from step {} ({}; {:.0f} s of training before)", trainer.step(),
            paths.checkpoint.string(), previous_active_s);
  }
  // A run that fails must leave the model it started from: keep it until this run finishes.
  const bool kept_previous = KeepPreviousModel(paths);
  LogInfo("training {} ({}): {} train / {} held-out views at {}x{}, {} parameters, {} iterations",
          options.preset + (DeviceOf(trainer.field()) == FieldDevice::kCuda ? ", on the GPU" : ""),
          trainer.field().Type(), data.train_views().size(),
          data.heldout_views().size(), data.views()[0].camera.width, data.views()[0].camera.height,
          trainer.field().NumParameters(), trainer.options().iterations);
  auto last_print = std::chrono::steady_clock::now() - std::chrono::hours(1);
  double elapsed_s = 0.0;
  trainer.SetIterationCallback([&](const train::IterationInfo& info) {
    elapsed_s = info.elapsed_s;
    if (!context.print_progress) return;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_print < std::chrono::seconds(2) && info.step != info.total_steps) return;
    last_print = now;
    std::cerr << IterationLine(info) << "\n";
  });
  // config.json is written with each checkpoint (never before the first one), so it always
  // describes the checkpoint beside it.
  trainer.SetCheckpointCallback([&](const train::CheckpointInfo& info) {
    WriteJsonFile(paths.config, trainer.config());
    if (context.record_progress) {
      context.record_progress({{"step", info.step},
                               {"active_s", previous_active_s + elapsed_s},
                               {"checkpoint", info.path.string()}});
    }
  });
  struct ActiveTrainer {  // registers the trainer with the stop token for the duration of Run()
    StopToken* token;
    ActiveTrainer(StopToken* t, train::Trainer* trainer) : token(t) {
      if (token) token->SetActiveTrainer(trainer);
    }
    ~ActiveTrainer() {
      if (token) token->SetActiveTrainer(nullptr);
    }
  } active(context.stop, &trainer);
  if (context.StopRequested()) trainer.RequestStop();  // a stop that came before registration
  summary.train = trainer.Run();
  summary.checkpoint = paths.checkpoint;
  summary.preset = options.preset;
  summary.budget_s = run_options.time_budget_s;
  summary.device = FieldDeviceName(DeviceOf(trainer.field()));
  if (summary.train.termination == train::Termination::kDiverged) {
    if (kept_previous) {
      RestorePreviousModel(paths);
      summary.train.message += " The previous model is kept in " + paths.model_dir.string() +
                               " (this run's checkpoint is not written).";
    }
    summary.previous_model_kept = kept_previous;
    if (!kept_previous) WriteJsonFile(paths.summary, summary.ToJson());
    return summary;
  }
  WriteJsonFile(paths.summary, summary.ToJson());
  if (!summary.Interrupted()) DropPreviousModel(paths);
  return summary;
}

StageSpec MakeTrainStage(const fs::path& project, const TrainStageOptions& options) {
  std::vector<fs::path> inputs;
  if (options.input.empty()) {
    inputs = {project / "poses", project / "frames"};
  } else {
    inputs = {options.input};
  }
  return MakeStage("train", options, inputs,
                   {project::ProjectLayout(project).CheckpointFile(), project::ProjectLayout(project).TrainSummaryFile()},
                   [project, options](const StageContext& context) {
                     TrainStageOptions run = options;
                     if (context.resume) run.resume = TrainResume::kIfPresent;
                     const TrainStageSummary summary = RunTrainStage(project, run, context);
                     if (summary.train.termination == train::Termination::kDiverged) {
                       throw UserError(summary.checkpoint.string(),
                                       summary.previous_model_kept
                                           ? "training diverged; the previous model is kept"
                                           : "training diverged",
                                       summary.train.message, "a lower --lr or another preset");
                     }
                     return StageOutcome{summary.Interrupted() ? StageStatus::kInterrupted
                                                               : StageStatus::kDone,
                                         summary.ToJson(), summary.BriefReport()};
                   });
}

}  // namespace plantnerf::pipeline
