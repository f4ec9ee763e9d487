// `plantnerf run <video|image folder|dataset> -o <project> [--preset fast] [--n 30]
//  [--strategy visar|uniform] [--time-budget 3m] [--iters N] [--poses-from DATASET] [--calibration DIR] [--alpha 0.1]
//  [--from STAGE] [--to STAGE] [--force]`: one plant end to end (core/pipeline/runner.h):
// select → pose → masks → train → uncertainty → calibration → mesh → guide → report, resumable through
// <project>/project.json. Ctrl-C (SIGTERM, SIGHUP) during training stops with a checkpoint (exit
// 130; 75 after SIGTERM/SIGHUP); the next run
// skips what is done and continues training from the checkpoint.
#include <filesystem>
#include <iostream>

#include "app/plantnerf/command.h"
#include "app/plantnerf/option_flags.h"
#include "core/masks/mask_options.h"
#include "core/pipeline/interrupt.h"
#include "core/pipeline/runner.h"
#include "core/pipeline/train_stage.h"
#include "core/train/train_options.h"
#include "core/project/layout.h"
#include "core/util/duration.h"

namespace plantnerf::cli {
namespace {

struct RunArgs {
  std::string input;
  std::string project;
  std::string time_budget;
  std::string background;
  std::string poses_from;
  std::string calibration;
  pipeline::RunOptions options;
  Json masks = Json::object();  // flags made from masks::MaskOptions::Table()
};

int RunRun(const RunArgs& args, const GlobalFlags& flags) {
  namespace fs = std::filesystem;
  pipeline::RunOptions options = args.options;
  options.input = args.input;
  options.poses_from = args.poses_from;
  options.calibration = args.calibration;
  if (!args.time_budget.empty()) options.time_budget_s = ParseDuration(args.time_budget, "--time-budget");
  if (!args.background.empty()) options.background = pipeline::ParseBackground(args.background, "--background");
  options.masks.UpdateFromJson(args.masks, "run");
  if (!options.masks.masks_dir.empty()) options.masks.masks_dir = fs::absolute(options.masks.masks_dir);
  const fs::path project = fs::absolute(args.project).lexically_normal();
  const pipeline::InterruptibleRun interruptible(flags.threads, !flags.json && !flags.quiet);
  const pipeline::StageContext& context = interruptible.context();
  const pipeline::PlantRunSummary summary =
      pipeline::RunPlant(project, options, context, /*print=*/!flags.json && !flags.quiet);
  std::string text = "== time per stage\n" + summary.stages.TimeTable() + "\nproject: " + project.string();
  if (summary.stages.interrupted) {
    text += "\ninterrupted: run the same command again to continue (done stages are skipped)";
  }
  PrintSummary(flags, summary.ToJson(), text);
  return summary.stages.interrupted ? interruptible.ExitCode() : kExitOk;
}

CommandRunner SetupRun(CLI::App* app, const GlobalFlags& flags) {
  auto args = std::make_shared<RunArgs>();
  pipeline::RunOptions& o = args->options;
  app->add_option("input", args->input, "Video file, folder of images, or a dataset with poses")->required();
  app->add_option("-o,--output", args->project, "Project folder (created; project.json records each stage)")
      ->required();
  app->add_option("--preset", o.preset, "Field preset: fast, balanced, paper or a .json path")->capture_default_str();
  app->add_option("-n,--n", o.num_frames, "Frames to select (video / image folder input)")->capture_default_str()
      ->check(IntegerIn(3, 100000));
  app->add_option("--strategy", o.strategy, "Frame selection: visar (scores + NMS) or uniform (evenly spaced)")
      ->capture_default_str();
  app->add_option("--time-budget", args->time_budget, "Training wall-clock budget: 600, 90s, 3m, 1h");
  app->add_option("--iters", o.iterations, "Training iterations (default: the preset's)")
      ->check(IntegerIn(1, 100000000));
  app->add_option("--poses-from", args->poses_from,
                  "Import known poses from this dataset instead of running COLMAP");
  app->add_option("--calibration", args->calibration,
                  "Calibration store to apply (plantnerf calibrate output); default: none");
  app->add_option("--alpha", o.alpha, "Miscoverage level α of the mesh filter")->capture_default_str()
      ->check(NumberIn(0, 1, /*above_lo=*/true));
  app->add_option("--background", args->background, "Training background r,g,b in [0, 1] (default: the preset's)");
  app->add_option("--downscale", o.downscale, "Downscale images for training by this factor")->capture_default_str()
      ->check(IntegerIn(1, 64));
  app->add_option("--holdout-every", o.holdout_every, "Hold out frame i when i % N == 0")->capture_default_str()
      ->check(IntegerIn(0, 100000));
  app->add_option("--K", o.uncertainty_passes, "MC-Dropout passes of the uncertainty maps")->capture_default_str()
      ->check(IntegerIn(2, 256));
  app->add_option("--mesh-resolution", o.mesh_resolution, "Marching-cubes grid points along the longest side")
      ->capture_default_str()
      ->check(IntegerIn(8, 1024));
  app->add_option("--guide-passes", o.guide_passes, "MC-Dropout passes per guidance view")->capture_default_str()
      ->check(IntegerIn(1, 256));
  app->add_option("--guide-size", o.guide_size, "Guidance virtual view size in pixels")->capture_default_str()
      ->check(IntegerIn(8, 2048));
  app->add_option("--from", o.from_stage, "Rerun this stage and every later one (select, pose, masks, train, "
                                          "uncertainty, calibration, mesh, guide, report)");
  app->add_option("--to", o.to_stage, "Stop after this stage");
  app->add_flag("--force", o.force, "Rerun every stage, even those that are up to date");
  app->add_option("--checkpoint-minutes", o.checkpoint_minutes,
                  "Also write a training checkpoint every this many minutes (0: by steps only)");
  AddTableFlags(app, train::TrainOptions::Table(), &o.training);
  AddTableFlags(app, masks::MaskOptions::Table(), &args->masks);
  return [args, &flags]() { return RunRun(*args, flags); };
}

}  // namespace

PLANTNERF_REGISTER_COMMAND(run, "run",
                           "One plant end to end: select, pose, masks, train, uncertainty, calibration, "
                           "mesh, guidance, report (resumable)",
                           SetupRun);

}  // namespace plantnerf::cli
