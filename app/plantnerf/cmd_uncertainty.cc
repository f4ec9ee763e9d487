// `plantnerf uncertainty <project> [--K 20] [--all-test | --view K …] [-o <project>/maps]`:
// K-pass MC-Dropout maps of a trained model (core/uncertainty/maps.h): float TIFFs of ĉ, U_al,
// U_ep, U_total, depth and opacity, heatmap PNGs with colour bars and units, uncertainty.json, and
// from the held-out views the plant's residual file maps/residuals.bin that `plantnerf calibrate`
// and `plantnerf coverage` read. Default: every held-out view. `plantnerf render --uncertainty
// [--K 20]` writes the same maps; this command adds the seed, view lists, colormap and
// --no-heatmaps.
#include <filesystem>

#include <fmt/format.h>

#include "app/plantnerf/command.h"
#include "core/io/dataset.h"
#include "core/train/checkpoint.h"
#include "core/train/project.h"
#include "core/train/training_data.h"
#include "core/uncertainty/maps.h"
#include "core/util/threads.h"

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
  namespace fs = std::filesystem;
  const fs::path project(args.project);
  const fs::path checkpoint_path =
      args.checkpoint.empty() ? project / "model" / "checkpoint.bin" : fs::path(args.checkpoint);
  const fs::path maps_dir = args.output.empty() ? project / "maps" : fs::path(args.output);
  uncertainty::MapsOptions options;
  options.mc.passes = args.passes;
  options.mc.seed = args.seed;
  options.write_heatmaps = !args.no_heatmaps;
  options.colormap = ParseColormap(args.colormap, "--colormap");
  std::string error;
  if (!options.IsValid(&error)) throw UserError("--K", error, std::to_string(args.passes), "K ≥ 2");
  ThreadPool pool(flags.threads);
  train::TrainedModel trained = train::LoadTrainedModel(checkpoint_path, &pool);
  train::LoadedModel& model = trained.model;
  const train::TrainingData data =
      train::TrainingData::FromDataset(LoadDataset(trained.dataset), trained.data_options);
  std::vector<int> views = args.views;
  if (args.all_views) {
    views.clear();
    for (int v = 0; v < static_cast<int>(data.views().size()); ++v) views.push_back(v);
  } else if (views.empty()) {
    views = data.heldout_views();
    if (views.empty()) {
      throw UserError("uncertainty", "the model has no held-out views", "", "--view K or --all");
    }
  }
  const uncertainty::MapsSummary summary =
      uncertainty::WriteUncertaintyMaps(model, data, views, maps_dir, options, &pool);
  PrintSummary(flags, summary.ToJson(), summary.message);
  return kExitOk;
}

CommandRunner SetupUncertainty(CLI::App* app, const GlobalFlags& flags) {
  auto args = std::make_shared<UncertaintyArgs>();
  app->add_option("project", args->project, "Project folder with model/checkpoint.bin")->required();
  app->add_option("--K", args->passes, "MC-Dropout passes (≥ 2)")->capture_default_str();
  app->add_option("--view", args->views, "Render these views (indices over all frames); default: every held-out view");
  app->add_flag("--all", args->all_views, "Render every view (training views too)");
  app->add_option("--seed", args->seed, "Seed of the dropout masks (pass k: DeriveSeed(seed, k))");
  app->add_option("--checkpoint", args->checkpoint, "Checkpoint (default: <project>/model/checkpoint.bin)");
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
