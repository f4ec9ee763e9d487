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
  Json values = Json::object();  // RunOptions fields given as flags, by JSON key
  Json training = Json::object();  // TrainOptions fields given as flags
  Json masks = Json::object();  // flags made from masks::MaskOptions::Table()
};

int RunRun(const RunArgs& args, const GlobalFlags& flags) {
  namespace fs = std::filesystem;
  pipeline::RunOptions options;
  options.UpdateFromJson(args.values, "run", /*base_dir=*/{});
  options.input = args.input;
  options.training = args.training;
  if (!args.time_budget.empty()) options.time_budget_s = ParseDuration(args.time_budget, "--time-budget");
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
  app->add_option("input", args->input, "Video file, folder of images, or a dataset with poses")->required();
  app->add_option("-o,--output", args->project, "Project folder (created; project.json records each stage)")
      ->required();
  app->add_option("--time-budget", args->time_budget, "Training wall-clock budget: 600, 90s, 3m, 1h");
  AddTableFlags(app, pipeline::RunOptions::Table(), &args->values);
  AddTableFlags(app, train::TrainOptions::Table(), &args->training, {}, "the preset");
  AddTableFlags(app, masks::MaskOptions::Table(), &args->masks);
  return [args, &flags]() { return RunRun(*args, flags); };
}

}  // namespace

PLANTNERF_REGISTER_COMMAND(run, "run",
                           "One plant end to end: select, pose, masks, train, uncertainty, calibration, "
                           "mesh, guidance, report (resumable)",
                           SetupRun);

}  // namespace plantnerf::cli
