// `plantnerf uncertainty <project> [--K 20] [--all-test | --view K …] [-o <project>/maps]`:
// K-pass MC-Dropout maps of a trained model (core/uncertainty/maps.h): float TIFFs of ĉ, U_al,
// U_ep, U_total, depth and opacity, heatmap PNGs with colour bars and units, uncertainty.json, and
// from the held-out views the plant's residual file maps/residuals.bin that `plantnerf calibrate`
// and `plantnerf coverage` read. Default: every held-out view. `plantnerf render --uncertainty
// [--K 20]` writes the same maps; this command adds the seed, view lists, colormap and
// --no-heatmaps. The work is pipeline::RunUncertaintyStage, as in `plantnerf run`.
#include "app/plantnerf/command.h"
#include "core/pipeline/uncertainty_stage.h"
#include "core/uncertainty/maps.h"

namespace plantnerf::cli {
namespace {

struct UncertaintyArgs {
  std::string project;
  std::string checkpoint;
  std::string output;
  std::vector<int> views;
  bool all_views = false;
  int passes = uncertainty::kDefaultPasses;
  uint64_t seed = uncertainty::McDropoutOptions{}.seed;
  bool no_heatmaps = false;
  std::string colormap = "viridis";
};

int RunUncertainty(const UncertaintyArgs& args, const GlobalFlags& flags) {
  pipeline::UncertaintyStageOptions options;
  options.checkpoint = args.checkpoint;
  options.output = args.output;
  options.views = args.views;
  options.all_views = args.all_views;
  options.maps.mc.passes = args.passes;
  options.maps.mc.seed = args.seed;
  options.maps.write_heatmaps = !args.no_heatmaps;
  options.maps.colormap = ParseColormap(args.colormap, "--colormap");
  pipeline::StageContext context;
  context.num_threads = flags.threads;
  const uncertainty::MapsSummary summary =
      pipeline::RunUncertaintyStage(args.project, options, context);
  PrintSummary(flags, summary.ToJson(), summary.message);
  return kExitOk;
}

CommandRunner SetupUncertainty(CLI::App* app, const GlobalFlags& flags) {
  auto args = std::make_shared<UncertaintyArgs>();
  app->add_option("project", args->project, "Project folder with a trained model (plantnerf train)")->required();
  app->add_option("--K", args->passes, "MC-Dropout passes (≥ 2)")->capture_default_str()
      ->check(IntegerIn(2, 256));
  app->add_option("--view", args->views, "Render these views (indices over all frames); default: every held-out view")
      ->check(IntegerIn(0, 1000000));
  app->add_flag("--all", args->all_views, "Render every view (training views too)");
  app->add_option("--seed", args->seed, "Seed of the dropout masks (pass k: DeriveSeed(seed, k))");
  app->add_option("--checkpoint", args->checkpoint, "Checkpoint file (default: the project's model)");
  app->add_option("-o,--output", args->output, "Folder for the maps (default: <project>/maps)");
  app->add_flag("--no-heatmaps", args->no_heatmaps, "Only the float TIFFs (no heatmap PNGs)");
  app->add_option("--colormap", args->colormap, "viridis, turbo or magma")->capture_default_str();
  return [args, &flags]() { return RunUncertainty(*args, flags); };
}

}  // namespace

PLANTNERF_REGISTER_COMMAND(uncertainty, "uncertainty",
                           "MC-Dropout uncertainty maps (U_al, U_ep, U_total) and the residual file",
                           SetupUncertainty);

}  // namespace plantnerf::cli
