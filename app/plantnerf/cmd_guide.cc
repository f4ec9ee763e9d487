// `plantnerf guide <project> [--azimuth-bins 12] [--elevation-bins 3] [--size 32] [--passes 8]`:
// re-capture guidance (core/guidance) from a trained model. Renders U_ep and U_al from a virtual
// camera per direction bin and writes <project>/guidance.json and <project>/guidance.png.
#include <filesystem>

#include <fmt/format.h>

#include "app/plantnerf/command.h"
#include "core/guidance/field_view_uncertainty.h"
#include "core/guidance/guidance.h"
#include "core/guidance/guidance_map.h"
#include "core/io/dataset.h"
#include "core/mesh/traits.h"
#include "core/train/checkpoint.h"
#include "core/train/project.h"
#include "core/util/threads.h"

namespace plantnerf::cli {
namespace {

struct GuideArgs {
  std::string project;
  std::string checkpoint;
  guidance::GuidanceOptions options;
  guidance::FieldViewOptions view;
};

// Centre of the occupied cells' bounding box, in world (the scene box centre when none).
Eigen::Vector3d PlantCenter(const train::LoadedModel& model) {
  const OccupancyGrid& grid = *model.grid;
  const int r = grid.resolution();
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1.0f), hi = Eigen::Vector3f::Zero();
  for (int k = 0; k < r; ++k)
    for (int j = 0; j < r; ++j)
      for (int i = 0; i < r; ++i)
        if (grid.IsCellOccupied(i, j, k)) {
          const Eigen::Vector3f c = (Eigen::Vector3f(i, j, k) + Eigen::Vector3f::Constant(0.5f)) / r;
          lo = lo.cwiseMin(c);
          hi = hi.cwiseMax(c);
        }
  const Eigen::Vector3f centre = (lo.x() <= hi.x()) ? Eigen::Vector3f(0.5f * (lo + hi)) : Eigen::Vector3f::Constant(0.5f);
  return model.box.ToWorld(centre).cast<double>();
}

int RunGuide(const GuideArgs& args, const GlobalFlags& flags) {
  namespace fs = std::filesystem;
  const fs::path project(args.project);
  const fs::path checkpoint_path =
      args.checkpoint.empty() ? project / "model" / "checkpoint.bin" : fs::path(args.checkpoint);
  std::string error;
  if (!args.options.IsValid(&error)) throw UserError("guide", error);
  if (!args.view.IsValid(&error)) throw UserError("guide", error);
  ThreadPool pool(flags.threads);
  train::TrainedModel trained = train::LoadTrainedModel(checkpoint_path, &pool);
  train::LoadedModel& model = trained.model;
  const fs::path& dataset_path = trained.dataset;
  LoadDatasetOptions load;
  load.check_images_exist = false;
  load.check_image_size = false;
  const Dataset dataset = LoadDataset(dataset_path, load);
  guidance::GuidanceScene scene;
  std::vector<Eigen::Vector3d> ups;
  for (const auto& frame : dataset.frames) {
    scene.training_centers_in_world.push_back(CameraCenterInWorld(frame.cam_from_world));
    ups.push_back(frame.cam_from_world.rotation.conjugate() * Eigen::Vector3d(0, -1, 0));
  }
  const mesh::UpAxis up = mesh::EstimateUpAxis(scene.training_centers_in_world, ups);
  scene.up_in_world = up.up_in_world;
  scene.plant_center_in_world = PlantCenter(model);
  scene.units = DetectDatasetFormat(dataset_path) == "romi" ? "mm" : "unknown";
  const train::ModelView view = model.View();
  const guidance::Guidance g =
      guidance::ComputeGuidance(scene, args.options, guidance::FieldViewUncertainty(view, args.view, &pool));
  Json json = g.ToJson(scene, args.options);
  json["up_axis_source"] = up.source;
  json["checkpoint"] = checkpoint_path.string();
  json["mc_passes"] = args.view.mc_passes;
  json["image_size"] = args.options.image_size;
  WriteJsonFile(project / "guidance.json", json);
  guidance::WriteGuidanceMap(project / "guidance.png", g, scene, args.options);
  std::string text = g.message + "\n";
  for (int r = 0; r < std::min<int>(args.options.top_k, g.ranking.size()); ++r) {
    const auto& b = g.bins[g.ranking[r]];
    text += fmt::format("  {}. azimuth {:5.1f}°, elevation {:5.1f}°: U_ep {:.4g}, U_al {:.4g}, {} training cameras — {}\n",
                        r + 1, b.azimuth_deg, b.elevation_deg, b.uncertainty.mean_u_ep,
                        b.uncertainty.mean_u_al, b.training_cameras, b.advice);
  }
  text += fmt::format("wrote {} and {}\n", (project / "guidance.json").string(), (project / "guidance.png").string());
  PrintSummary(flags, json, text);
  return kExitOk;
}

CommandRunner SetupGuide(CLI::App* app, const GlobalFlags& flags) {
  auto args = std::make_shared<GuideArgs>();
  app->add_option("project", args->project, "Project folder with model/checkpoint.bin")->required();
  app->add_option("--azimuth-bins", args->options.azimuth_bins, "Direction bins around the plant")->capture_default_str();
  app->add_option("--elevation-bins", args->options.elevation_bins, "Direction bins in elevation")->capture_default_str();
  app->add_option("--size", args->options.image_size, "Virtual view size in pixels")->capture_default_str();
  app->add_option("--passes", args->view.mc_passes, "MC-dropout passes per view")->capture_default_str();
  app->add_option("--top", args->options.top_k, "Recommendations listed")->capture_default_str();
  app->add_option("--checkpoint", args->checkpoint, "Checkpoint (default: <project>/model/checkpoint.bin)");
  return [args, &flags]() { return RunGuide(*args, flags); };
}

}  // namespace

PLANTNERF_REGISTER_COMMAND(guide, "guide", "Re-capture guidance: where to film again, and why",
                           SetupGuide);

}  // namespace plantnerf::cli
