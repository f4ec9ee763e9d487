// `plantnerf train <project> --preset fast [--iters N] [--time-budget 10m] [--downscale 2]`:
// trains the dual-head field on a project's posed frames and writes model/checkpoint.bin,
// model/config.json, model/train_log.csv and model/train_summary.json. Ctrl-C stops cleanly
// with a final checkpoint (resume with --resume).
#include <atomic>
#include <chrono>
#include <csignal>
#include <cmath>
#include <algorithm>
#include <iostream>
#include <vector>

#include <fmt/format.h>

#include "app/plantnerf/command.h"
#include "core/io/dataset.h"
#include "core/train/presets.h"
#include "core/train/project.h"
#include "core/train/trainer.h"
#include "core/util/file.h"
#include "core/util/logging.h"

namespace plantnerf::cli {
namespace {

std::atomic<train::Trainer*> g_trainer{nullptr};

extern "C" void OnInterrupt(int) {
  if (train::Trainer* t = g_trainer.load()) t->RequestStop();
}

struct TrainArgs {
  std::string input;
  std::string output;
  std::string preset = "fast";
  int64_t iterations = 0;
  std::string time_budget;
  int downscale = 1;
  int holdout_every = 8;
  int max_frames = 0;
  double learning_rate = 0;
  int batch_rays = 0;
  int64_t seed = -1;
  std::string loss;
  bool resume = false;
  bool print_config = false;
  bool no_early_stop = false;
  std::string background;
};

// The CLI's overrides of the preset's training section.
Json Overrides(const TrainArgs& a, const GlobalFlags& flags) {
  Json o = Json::object();
  o["preset"] = a.preset;
  if (a.iterations > 0) o["iterations"] = a.iterations;
  if (!a.time_budget.empty()) o["time_budget_s"] = train::ParseDuration(a.time_budget, "--time-budget");
  if (a.learning_rate > 0) o["learning_rate"] = a.learning_rate;
  if (a.batch_rays > 0) o["batch_rays"] = a.batch_rays;
  if (a.seed >= 0) o["seed"] = static_cast<uint64_t>(a.seed);
  if (!a.loss.empty()) o["loss"] = a.loss;
  if (a.no_early_stop) o["early_stop"] = false;
  if (!a.background.empty()) {
    std::vector<double> rgb;
    size_t start = 0;
    while (start <= a.background.size()) {
      const size_t comma = std::min(a.background.find(',', start), a.background.size());
      try {
        rgb.push_back(std::stod(a.background.substr(start, comma - start)));
      } catch (const std::exception&) {
        rgb.clear();
        break;
      }
      start = comma + 1;
    }
    if (rgb.size() != 3) {
      throw UserError("--background", "not a colour", a.background, "r,g,b in [0, 1], e.g. 1,1,1");
    }
    o["background"] = rgb;
  }
  o["threads"] = flags.threads;
  return o;
}

int RunTrain(const TrainArgs& args, const GlobalFlags& flags) {
  const Json preset = train::LoadPreset(args.preset);
  const Json overrides = Overrides(args, flags);
  if (args.print_config && args.input.empty()) {
    Json config = preset;
    train::TrainOptions options;
    options.UpdateFromJson(preset.value("training", Json::object()), args.preset + ": training");
    options.UpdateFromJson(overrides, "command line");
    config["training"] = options.ToJson();
    std::cout << config.dump(2) << std::endl;
    return kExitOk;
  }
  if (args.input.empty()) throw UserError("train", "no project or dataset given", "", "plantnerf train <project>");
  const train::ProjectPaths paths = train::ResolveProject(args.input, args.output);
  // Options that shape the data come from the preset and the CLI too.
  train::TrainOptions options;
  options.UpdateFromJson(preset.value("training", Json::object()), args.preset + ": training");
  options.UpdateFromJson(overrides, "command line");
  train::TrainingDataOptions data_options;
  data_options.downscale = args.downscale;
  data_options.holdout_every = args.holdout_every;
  data_options.max_frames = args.max_frames;
  data_options.bounds_margin = options.bounds_margin;
  for (int c = 0; c < 3; ++c) data_options.background[c] = options.background[c];
  const Dataset dataset = LoadDataset(paths.dataset);
  LogInfo("loading {} frames from {} (downscale {})", dataset.frames.size(), paths.dataset.string(),
          args.downscale);
  const train::TrainingData data = train::TrainingData::FromDataset(dataset, data_options);
  Json config = train::ResolveRunConfig(preset, overrides, data);
  config["data"] = train::DataSectionJson(paths.dataset, data_options);
  if (args.print_config) {
    std::cout << config.dump(2) << std::endl;
    return kExitOk;
  }
  train::Trainer trainer(config, &data);
  trainer.SetCheckpointPath(paths.checkpoint);
  trainer.SetLogPath(paths.log);
  if (args.resume) {
    if (!std::filesystem::exists(paths.checkpoint)) {
      throw UserError(paths.checkpoint.string(), "--resume: no checkpoint to resume from");
    }
    trainer.LoadCheckpoint(paths.checkpoint);
    LogInfo("resuming from step {}", trainer.step());
  }
  WriteJsonFile(paths.config, trainer.config());
  LogInfo("training {} ({}): {} train / {} held-out views at {}x{}, {} parameters, {} iterations",
          args.preset, trainer.field().Type(), data.train_views().size(), data.heldout_views().size(),
          data.views()[0].camera.width, data.views()[0].camera.height, trainer.field().NumParameters(),
          trainer.options().iterations);
  auto last_print = std::chrono::steady_clock::now() - std::chrono::hours(1);
  if (!flags.json && !flags.quiet) {
    trainer.SetIterationCallback([&](const train::IterationInfo& info) {
      const auto now = std::chrono::steady_clock::now();
      if (now - last_print < std::chrono::seconds(2) && info.step != info.total_steps) return;
      last_print = now;
      std::string heldout = std::isfinite(info.heldout_psnr) ? fmt::format("{:.2f} dB", info.heldout_psnr) : "-";
      std::cerr << fmt::format(
          "step {:>6}/{}  {:6.1f} it/s  {:6.3f} M samples/s  {:5.1f} samples/ray  loss {:8.4f}  "
          "train {:5.2f} dB  held-out {}  occupancy {:4.1f} %  {:5.0f} s\n",
          info.step, info.total_steps, info.iterations_per_second, info.samples_per_second * 1e-6,
          info.samples_per_ray, info.loss, info.train_psnr, heldout, 100.0 * info.occupied_fraction,
          info.elapsed_s);
    });
  }
  g_trainer = &trainer;
  auto previous = std::signal(SIGINT, OnInterrupt);
  train::TrainSummary summary;
  try {
    summary = trainer.Run();
  } catch (...) {
    g_trainer = nullptr;
    std::signal(SIGINT, previous);
    throw;
  }
  g_trainer = nullptr;
  std::signal(SIGINT, previous);
  Json summary_json = summary.ToJson();
  summary_json["checkpoint"] = paths.checkpoint.string();
  summary_json["preset"] = args.preset;
  WriteJsonFile(paths.summary, summary_json);
  PrintSummary(flags, summary_json,
               summary.BriefReport() + "\nModel written to " + paths.checkpoint.string());
  if (summary.termination == train::Termination::kUserStop) return kExitInterrupted;
  if (summary.termination == train::Termination::kDiverged) return kExitUserError;
  return kExitOk;
}

CommandRunner SetupTrain(CLI::App* app, const GlobalFlags& flags) {
  auto args = std::make_shared<TrainArgs>();
  app->add_option("project", args->input,
                  "Project folder (with poses/transforms.json) or a dataset (transforms.json, "
                  "COLMAP model, ROMI scan)");
  app->add_option("-o,--output", args->output,
                  "Project folder for model/ (default: the project, or the dataset's folder)");
  app->add_option("--preset", args->preset, "Preset name (fast, balanced, paper) or a .json path")
      ->capture_default_str();
  app->add_option("--iters", args->iterations, "Iterations (default: the preset's)");
  app->add_option("--time-budget", args->time_budget, "Wall-clock budget: 600, 90s, 10m, 1h");
  app->add_option("--downscale", args->downscale, "Downscale images by this integer factor")
      ->check(CLI::PositiveNumber)->capture_default_str();
  app->add_option("--holdout-every", args->holdout_every,
                  "Hold out frame i when i % N == 0 (0: none)")->capture_default_str();
  app->add_option("--max-frames", args->max_frames, "Use at most N frames, evenly spaced (0: all)");
  app->add_option("--lr", args->learning_rate, "Peak learning rate (default: the preset's)");
  app->add_option("--batch", args->batch_rays, "Rays per step (default: the preset's)");
  app->add_option("--seed", args->seed, "Random seed (default: the preset's)");
  app->add_option("--loss", args->loss, "nll, beta_nll or mse (default: the preset's)");
  app->add_option("--background", args->background,
                  "Colour behind the scene, r,g,b in [0, 1] (default: the preset's, black)");
  app->add_flag("--resume", args->resume, "Continue from model/checkpoint.bin");
  app->add_flag("--no-early-stop", args->no_early_stop, "Do not stop on a held-out PSNR plateau");
  app->add_flag("--print-config", args->print_config,
                "Print the resolved config (preset + options; with a project also the capacity "
                "rule and scene box) and exit");
  return [args, &flags]() { return RunTrain(*args, flags); };
}

}  // namespace

PLANTNERF_REGISTER_COMMAND(train, "train", "Train the uncertainty-aware radiance field", SetupTrain);

}  // namespace plantnerf::cli
