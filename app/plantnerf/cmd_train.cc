// `plantnerf train <project> --preset fast [--iters N] [--time-budget 10m] [--downscale 2]`:
// trains the dual-head field on a project's posed frames and writes model/checkpoint.bin,
// model/config.json, model/train_log.csv and model/train_summary.json. Ctrl-C (exit 130), SIGTERM
// and SIGHUP (exit 75) stop cleanly
// with a final checkpoint (resume with --resume). The work is pipeline::RunTrainStage, as in
// `plantnerf run`. With a mask flag (--segmentation, --masks, …) the frames' plant masks are
// written to <project>/masks first (pipeline::RunMasksStage, as `plantnerf segment`).
#include <iostream>

#include "app/plantnerf/command.h"
#include "app/plantnerf/option_flags.h"
#include "core/pipeline/interrupt.h"
#include "core/pipeline/masks_stage.h"
#include "core/pipeline/train_stage.h"
#include "core/train/train_options.h"
#include "core/project/layout.h"
#include "core/util/duration.h"

namespace plantnerf::cli {
namespace {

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
  Json training = Json::object();  // flags made from TrainOptions::Table()
  Json masks = Json::object();     // flags made from masks::MaskOptions::Table(); empty: no masks step
};

// The stage options the flags ask for.
pipeline::TrainStageOptions StageOptions(const TrainArgs& a) {
  pipeline::TrainStageOptions o;
  o.input = a.input;
  o.preset = a.preset;
  o.iterations = a.iterations;
  if (!a.time_budget.empty()) o.time_budget_s = ParseDuration(a.time_budget, "--time-budget");
  o.learning_rate = a.learning_rate;
  o.batch_rays = a.batch_rays;
  o.seed = a.seed;
  o.loss = a.loss;
  o.early_stop = !a.no_early_stop;
  if (!a.background.empty()) o.background = pipeline::ParseBackground(a.background, "--background");
  o.downscale = a.downscale;
  o.holdout_every = a.holdout_every;
  o.max_frames = a.max_frames;
  o.training = a.training;
  o.resume = a.resume ? pipeline::TrainResume::kRequired : pipeline::TrainResume::kNever;
  return o;
}

int RunTrain(const TrainArgs& args, const GlobalFlags& flags) {
  namespace fs = std::filesystem;
  const pipeline::TrainStageOptions options = StageOptions(args);
  if (args.print_config && args.input.empty()) {
    std::cout << pipeline::PresetConfig(options, flags.threads).dump(2) << std::endl;
    return kExitOk;
  }
  if (args.input.empty()) throw UserError("train", "no project or dataset given", "", "plantnerf train <project>");
  if (args.print_config) {
    std::cout << pipeline::PrepareTraining(args.output, options, flags.threads).config.dump(2) << std::endl;
    return kExitOk;
  }
  const pipeline::InterruptibleRun interruptible(flags.threads, !flags.json && !flags.quiet);
  const pipeline::StageContext& context = interruptible.context();
  if (!args.masks.empty()) {  // a mask flag was given: the masks step first, as `plantnerf segment`
    pipeline::MasksStageOptions masks;
    masks.input = args.input;
    masks.masks.UpdateFromJson(args.masks, "train");
    const fs::path project =
        args.output.empty() ? plantnerf::project::ResolveProject(args.input, "").project : fs::path(args.output);
    const masks::MaskSetSummary mask_summary = pipeline::RunMasksStage(project, masks, context);
    if (!flags.json && !flags.quiet) std::cerr << mask_summary.BriefReport() << std::endl;
  }
  const pipeline::TrainStageSummary summary = pipeline::RunTrainStage(args.output, options, context);
  PrintSummary(flags, summary.ToJson(), summary.BriefReport());
  if (summary.Interrupted()) return interruptible.ExitCode();
  if (summary.train.termination == train::Termination::kDiverged) return kExitUserError;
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
  app->add_option("--iters", args->iterations, "Iterations (default: the preset's)")
      ->check(IntegerIn(1, 100000000));
  app->add_option("--time-budget", args->time_budget, "Wall-clock budget: 600, 90s, 10m, 1h");
  app->add_option("--downscale", args->downscale, "Downscale images by this integer factor")
      ->check(IntegerIn(1, 64))->capture_default_str();
  app->add_option("--holdout-every", args->holdout_every,
                  "Hold out frame i when i % N == 0 (0: none)")->capture_default_str()
      ->check(IntegerIn(0, 100000));
  app->add_option("--max-frames", args->max_frames, "Use at most N frames, evenly spaced (0: all)")
      ->check(IntegerIn(0, 1000000));
  app->add_option("--lr", args->learning_rate, "Peak learning rate (default: the preset's)")
      ->check(NumberIn(0, 10, /*above_lo=*/true));
  app->add_option("--batch", args->batch_rays, "Rays per step (default: the preset's)")
      ->check(IntegerIn(1, 4194304));
  app->add_option("--seed", args->seed, "Random seed (default: the preset's)")
      ->check(IntegerIn(0, 9223372036854775807));
  app->add_option("--loss", args->loss, "nll, beta_nll or mse (default: the preset's)");
  app->add_option("--background", args->background,
                  "Colour behind the scene, r,g,b in [0, 1] (default: the preset's if it sets one, else the median colour of the image borders)");
  app->add_flag("--resume", args->resume,
                "Continue from the project's checkpoint (with another --iters: that total's schedules "
                "from the checkpoint's step on, annealing never undone; docs/formats.md §8)");
  app->add_flag("--no-early-stop", args->no_early_stop, "Do not stop on a held-out PSNR plateau");
  AddTableFlags(app, train::TrainOptions::Table(), &args->training, {}, "the preset");
  AddTableFlags(app, masks::MaskOptions::Table(), &args->masks);
  app->add_flag("--print-config", args->print_config,
                "Print the resolved config (preset + options; with a project also the capacity "
                "rule and scene box) and exit");
  return [args, &flags]() { return RunTrain(*args, flags); };
}

}  // namespace

PLANTNERF_REGISTER_COMMAND(train, "train", "Train the uncertainty-aware radiance field", SetupTrain);

}  // namespace plantnerf::cli
