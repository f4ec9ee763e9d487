// `plantnerf mesh <project> [--alpha 0.1] [--factor 1.5] [--no-filter] [--resolution N] [--no-masks]`:
// uncertainty-filtered marching cubes of a trained model. A thin wrapper around
// pipeline::RunMeshStage (core/pipeline/mesh_stage.h), which writes
//   <project>/mesh/plant.glb, plant.ply                       (filtered)
//   <project>/mesh/plant_unfiltered.glb, plant_unfiltered.ply
//   <project>/mesh/traits.json                                (traits, ranges, options, summary)
#include <filesystem>

#include <fmt/format.h>

#include "app/plantnerf/command.h"
#include "core/pipeline/mesh_stage.h"
#include "core/util/threads.h"

namespace plantnerf::cli {
namespace {

struct MeshArgs {
  std::string project;
  pipeline::MeshStageOptions options;
  bool no_filter = false;
  bool no_masks = false;
};

int RunMesh(const MeshArgs& args, const GlobalFlags& flags) {
  pipeline::MeshStageOptions options = args.options;
  options.filter = !args.no_filter;
  options.use_masks = !args.no_masks;
  if (!(options.alpha > 0 && options.alpha < 1)) {
    throw UserError("--alpha", "miscoverage level out of range", fmt::format("{}", options.alpha), "in (0, 1)");
  }
  ThreadPool pool(flags.threads);
  const pipeline::MeshStageSummary summary =
      pipeline::RunMeshStage(std::filesystem::path(args.project), options, &pool);
  PrintSummary(flags, summary.ToJson(), summary.message);
  return kExitOk;
}

CommandRunner SetupMesh(CLI::App* app, const GlobalFlags& flags) {
  auto args = std::make_shared<MeshArgs>();
  pipeline::MeshStageOptions& o = args->options;
  app->add_option("project", args->project, "Project folder with a trained model (plantnerf train)")->required();
  app->add_option("--alpha", o.alpha, "Miscoverage level α of q̂(α)")->capture_default_str()
      ->check(NumberIn(0, 1, /*above_lo=*/true));
  app->add_option("--factor", o.factor, "Factor on q̂ in the filter rule (the paper's 1.5)")->capture_default_str();
  app->add_option("--filter-rule", o.filter_rule,
                  "halfwidth: remove where factor·q̂·sqrt(U_total+ε) > τ; paper: where U_total > factor·q̂")
      ->capture_default_str();
  app->add_option("--tau", o.color_tolerance, "Colour tolerance τ of the halfwidth rule (RGB in [0, 1])")->capture_default_str();
  app->add_flag("--no-filter", args->no_filter, "Do not filter (plant.* equals plant_unfiltered.*)");
  app->add_option("--resolution", o.resolution,
                  "Grid points along the plant box's longest side (16…1024); 0: automatic, one "
                  "training pixel at the plant (times --voxel-factor)")
      ->capture_default_str()->check(IntegerIn(0, 1024));
  app->add_option("--voxel-factor", o.voxel_factor, "Automatic voxel in training pixels at the plant")
      ->capture_default_str();
  app->add_flag("--no-masks", args->no_masks,
                "Mesh the occupancy grid's box, not the plant masks' visual hull");
  app->add_option("--hull-fraction", o.hull.min_inside_fraction,
                  "A hull cell is plant when inside the masks in this fraction of the views seeing it")
      ->capture_default_str();
  app->add_option("--hull-dilate", o.hull.dilate_px, "Masks are grown by this many pixels for the hull")
      ->capture_default_str();
  app->add_option("--iso", o.iso,
                  "Density iso-level (unit-box units; 0: the highest ln 2 / (k · grid spacing), k = 1, "
                  "√2, 2 … 32, whose largest component holds --connected-fraction of the faces)")
      ->capture_default_str();
  app->add_option("--connected-height", o.connected_height,
                  "Automatic iso: the height of the largest component to reach, as a fraction of the "
                  "visual hull's plant height (0: none)")
      ->capture_default_str();
  app->add_option("--max-outside", o.max_outside_fraction,
                  "Automatic iso: stop before a rung whose fraction of vertices outside the plant masks "
                  "exceeds the first rung's by more than this (1: never)")
      ->capture_default_str();
  app->add_option("--connected-fraction", o.connected_fraction,
                  "Automatic iso: the face fraction of the largest component to reach (0: ln 2 / spacing)")
      ->capture_default_str();
  app->add_option("--passes", o.passes, "MC-dropout passes per point")->capture_default_str()
      ->check(IntegerIn(2, 256));
  app->add_option("--cal", o.cal, "Calibration store (default: <project>/calibration)");
  app->add_option("--units", o.units, "Length unit of the world (default: mm for ROMI, else unknown)")
      ->check(OneOf({"mm", "cm", "m", "unknown"}));
  app->add_option("--checkpoint", o.checkpoint, "Checkpoint file (default: the project's model)");
  return [args, &flags]() { return RunMesh(*args, flags); };
}

}  // namespace

PLANTNERF_REGISTER_COMMAND(mesh, "mesh", "Uncertainty-filtered mesh (glb, PLY) and plant traits",
                           SetupMesh);

}  // namespace plantnerf::cli
