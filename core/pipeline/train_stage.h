// The train stage: the dual-head field on a project's posed frames (core/train). Writes
// model/checkpoint.bin, model/config.json, model/train_log.csv and model/train_summary.json.
// `plantnerf train` and the pipeline both call RunTrainStage. A stop request (StageContext::stop,
// SIGINT, SIGTERM, SIGHUP) ends training after the current step with a final checkpoint; with
// resume the trainer continues bit-exactly from model/checkpoint.bin (core/train/trainer.h).
// config.json is written together with each checkpoint. While a run goes on, the model it started
// over is kept as model/*.prev.* (checkpoint.prev.bin, ...): a diverged run puts it back, a
// finished run removes it, an interrupted one leaves it for the run that continues.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/pipeline/stage.h"
#include "core/project/layout.h"
#include "core/train/train_options.h"
#include "core/model/training_data.h"
#include "core/train/view_metrics.h"
#include "core/util/json.h"

namespace plantnerf::pipeline {

// When the train stage continues from an existing checkpoint.
enum class TrainResume {
  kNever,     // always start from the seed (default)
  kRequired,  // continue from model/checkpoint.bin; a missing one is a UserError (--resume)
  kIfPresent, // continue when the checkpoint exists (the pipeline after an interruption)
};

// Options of the train stage: the preset plus the command line's overrides of it.
struct TrainStageOptions {
  std::filesystem::path input;      // project folder or dataset; empty: the project folder itself
  std::string preset = "fast";      // preset name (fast, balanced, paper) or a .json path
  int64_t iterations = 0;           // > 0: override the preset's iterations
  double time_budget_s = 0.0;       // > 0: wall-clock budget in seconds
  double learning_rate = 0.0;       // > 0: peak learning rate
  int batch_rays = 0;               // > 0: rays per step
  int64_t seed = -1;                // ≥ 0: random seed
  std::string loss;                 // non-empty: nll, beta_nll or mse
  bool early_stop = true;           // false: never stop on a held-out PSNR plateau
  std::vector<double> background;   // empty: the preset's if it sets one, else the
                                    // images' border colour (EstimateBackground); else r, g, b
  int downscale = 1;                // downscale images by this integer factor (≥ 1); 0:
                                    // automatic (AutoDownscale)
  int holdout_every = 8;            // hold out frame i when i % N == 0 (0: none)
  int max_frames = 0;               // use at most N frames, evenly spaced (0: all)
  Json training = Json::object();   // further overrides of the preset's "training" section, by
                                    // TrainOptions key (the CLI's flags from TrainOptions::Table())
  TrainResume resume = TrainResume::kNever;  // not part of ToJson (does not change the result)
  double checkpoint_minutes = 0.0;  // > 0: also a checkpoint every this many minutes of wall time
                                    // (a SIGKILL loses at most that much); not part of ToJson

  // Ranges of the overrides; the preset itself is checked when it is loaded.
  bool IsValid(std::string* error) const;
  // Everything but `resume` and `checkpoint_minutes`, for project.json and the resume check.
  Json ToJson() const;
  // The inverse of ToJson: FromJson(o.ToJson(), ...) gives back every field ToJson writes (not
  // `resume`). Missing keys (older projects) and unknown ones keep the defaults; a value of the
  // wrong type or out of range throws UserError naming `context` (the file and where in it), the
  // key, the value and what was expected.
  static TrainStageOptions FromJson(const Json& record, const std::string& context);
  // Reads "downscale", "holdout_every" and "max_frames" of `j` (ToJson's record or a model
  // config's "data" section); absent keys keep the current values. Errors as for FromJson.
  void UpdateDataOptionsFromJson(const Json& j, const std::string& context);
  // Reads "background" ([r, g, b], each in [0, 1]) of `section` (ToJson's "overrides" or a model
  // config's "training" section); absent keeps the current one. Errors as for FromJson.
  void UpdateBackgroundFromJson(const Json& section, const std::string& context);
  // The overrides of the preset's "training" section ({"preset", "iterations", ...,
  // "threads": num_threads}).
  Json Overrides(int num_threads) const;
};

// Parses "r,g,b" (each a number) for `option`; throws UserError naming it otherwise.
std::vector<double> ParseBackground(const std::string& text, const std::string& option);

// A run set up but not started: paths, the training views and the resolved config.
struct PreparedTraining {
  project::ProjectPaths paths;
  std::unique_ptr<model::TrainingData> data;
  Json config;  // ResolveRunConfig + the "data" section
};

// The preset with the overrides applied to its training section (no data: no capacity rule, no
// scene box), as `plantnerf train --print-config` without a project prints it.
Json PresetConfig(const TrainStageOptions& options, int num_threads);

// Loads the dataset of `project` / options.input and resolves the config (see
// project::ResolveProject for how `project` and options.input combine; either may be empty).
// The automatic downscale: the smallest integer factor that brings the longer image side to at
// most 640 px (480 px when a time budget under 10 minutes is set). 720×540 video → 2,
// 1440×1080 scan → 3, 200×200 synth → 1.
int AutoDownscale(int max_image_side, double time_budget_s);

PreparedTraining PrepareTraining(const std::filesystem::path& project,
                                 const TrainStageOptions& options, int num_threads);

// core/eval's SSIM of two RGB float images, as Trainer::SetSsimFunction takes it (the held-out
// SSIM of the summary). The train stage and the viewer's in-process run both use this one.
train::SsimFunction HeldoutSsimFunction();

// What the train stage did: the trainer's summary plus where the model went.
struct TrainStageSummary {
  train::TrainSummary train;        // termination, iterations, PSNR, speed, ...
  std::filesystem::path checkpoint; // model/checkpoint.bin
  std::string preset;               // the preset name or path
  bool resumed = false;             // continued from an existing checkpoint
  double budget_s = 0.0;            // the time budget this run got (0: none)
  std::string device = "cpu";       // where the field ran (core/field/field_backend.h)

  // train_summary.json: TrainSummary::ToJson plus "checkpoint", "preset", "resumed", and
  // "device" when the field did not run on the CPU (project.json keeps this summary).
  Json ToJson() const;
  // The trainer's paragraph plus where the model was written.
  std::string BriefReport() const;
  // True when training was stopped (RequestStop).
  bool Interrupted() const { return train.termination == train::Termination::kUserStop; }
  // A diverged run put back the model that was in model/ before it (checkpoint, config, log and
  // summary), so the project keeps its last good model.
  bool previous_model_kept = false;
};

// Trains (see the top of this file). With context.print_progress, prints a progress line at most
// every 2 s on stderr. A stop via context.stop ends with a checkpoint and a summary whose
// Interrupted() is true. When resuming with a time budget, the budget left (minus the active
// seconds recorded in context.previous_progress at the last checkpoint) is used. Throws
// UserError for bad input or a diverged run is reported in the summary.
TrainStageSummary RunTrainStage(const std::filesystem::path& project,
                                const TrainStageOptions& options, const StageContext& context);

// The train stage as the runner sees it: reads <project>/poses and <project>/frames (or the
// dataset options.input), writes model/checkpoint.bin and model/train_summary.json. An
// interrupted run is "interrupted"; on a resume the trainer continues from the checkpoint.
StageSpec MakeTrainStage(const std::filesystem::path& project, const TrainStageOptions& options);

}  // namespace plantnerf::pipeline
