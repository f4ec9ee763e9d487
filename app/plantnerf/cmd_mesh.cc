// `plantnerf mesh <project> [--alpha 0.1] [--factor 1.5] [--no-filter] [--resolution N]`:
// uncertainty-filtered marching cubes of a trained model (core/mesh). Writes
//   <project>/mesh/plant.glb, plant.ply                       (filtered: U_total ≤ factor·q̂(α))
//   <project>/mesh/plant_unfiltered.glb, plant_unfiltered.ply
//   <project>/mesh/traits.json                                (traits, ranges, options, summary)
// q̂(α) comes from --cal or <project>/calibration/ (plantnerf calibrate); without a store
// nothing is filtered and the summary says so.
#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "app/plantnerf/command.h"
#include "core/conformal/calibration_store.h"
#include "core/io/dataset.h"
#include "core/mesh/extract.h"
#include "core/mesh/mesh_export.h"
#include "core/mesh/traits.h"
#include "core/train/checkpoint.h"
#include "core/train/project.h"
#include "core/util/logging.h"
#include "core/util/threads.h"

namespace plantnerf::cli {
namespace {

struct MeshArgs {
  std::string project;
  std::string checkpoint;
  std::string cal;
  std::string units;
  double alpha = 0.1;
  double factor = 1.5;
  bool no_filter = false;
  int resolution = 192;
  float iso = 0.0f;
  int passes = 8;
};

int RunMesh(const MeshArgs& args, const GlobalFlags& flags) {
  namespace fs = std::filesystem;
  const fs::path project(args.project);
  const fs::path checkpoint_path =
      args.checkpoint.empty() ? project / "model" / "checkpoint.bin" : fs::path(args.checkpoint);
  if (!(args.alpha > 0 && args.alpha < 1)) {
    throw UserError("--alpha", "miscoverage level out of range", fmt::format("{}", args.alpha), "in (0, 1)");
  }
  ThreadPool pool(flags.threads);
  train::TrainedModel trained = train::LoadTrainedModel(checkpoint_path, &pool,
                                                        /*require_data=*/false);
  train::LoadedModel& model = trained.model;

  // Cameras (up axis, view directions) from the dataset the model was trained on.
  std::vector<Eigen::Vector3d> centers, ups;
  std::string units = args.units;
  if (trained.has_data) {
    const fs::path& dataset_path = trained.dataset;
    LoadDatasetOptions load;
    load.check_images_exist = false;
    load.check_image_size = false;
    const Dataset dataset = LoadDataset(dataset_path, load);
    for (const auto& frame : dataset.frames) {
      centers.push_back(CameraCenterInWorld(frame.cam_from_world));
      ups.push_back(frame.cam_from_world.rotation.conjugate() * Eigen::Vector3d(0, -1, 0));
    }
    if (units.empty() && DetectDatasetFormat(dataset_path) == "romi") units = "mm";
  }
  if (units.empty()) units = "unknown";
  const mesh::UpAxis up = mesh::EstimateUpAxis(centers, ups);

  mesh::MeshOptions options;
  options.resolution = args.resolution;
  options.iso = args.iso;
  options.mc_passes = args.passes;
  options.filter_factor = args.factor;
  options.filter = !args.no_filter;
  // Colour and uncertainty averaged over up to four training viewing directions.
  const Eigen::Vector3f centre = model.box.ToWorld(Eigen::Vector3f::Constant(0.5f));
  for (size_t i = 0; i < centers.size() && options.view_directions.size() < 4;
       i += std::max<size_t>(1, centers.size() / 4)) {
    options.view_directions.push_back((centre - centers[i].cast<float>()).normalized());
  }
  std::string q_source = "none";
  if (options.filter) {
    const fs::path cal = args.cal.empty() ? project / "calibration" : fs::path(args.cal);
    if (fs::exists(cal / "calibration.json") || !args.cal.empty()) {
      const conformal::CalibrationStore store = conformal::LoadCalibrationStore(cal);
      options.q_hat = store.Quantile().Quantile(args.alpha);
      q_source = cal.string();
      if (!std::isfinite(options.q_hat)) {
        LogWarning("q̂(α={}) is infinite ({} calibration scores are too few): nothing is filtered", args.alpha, store.metadata.n);
      }
    } else {
      LogWarning("no calibration store at {} (run plantnerf calibrate, or pass --cal): the mesh is not filtered", cal.string());
    }
  }
  const mesh::MeshResult result = mesh::ExtractMesh(*model.field, model.grid.get(), model.box, options);
  const mesh::PlantTraits filtered = mesh::ComputeTraits(result.filtered, up);
  const mesh::PlantTraits unfiltered = mesh::ComputeTraits(result.unfiltered, up);

  const fs::path out = project / "mesh";
  mesh::MeshExportOptions exp;
  exp.units = units;
  exp.up_axis = fmt::format("[{:.4f}, {:.4f}, {:.4f}] ({})", up.up_in_world.x(), up.up_in_world.y(),
                            up.up_in_world.z(), up.source);
  exp.extras = {{"alpha", args.alpha}, {"q_hat", std::isfinite(options.q_hat) ? Json(options.q_hat) : Json("inf")},
                {"filter_factor", args.factor}, {"filtered", true}};
  mesh::WriteMeshFiles(out, "plant", result.filtered, exp);
  exp.extras["filtered"] = false;
  mesh::WriteMeshFiles(out, "plant_unfiltered", result.unfiltered, exp);
  Json traits = mesh::TraitsReport(filtered, unfiltered, up, units);
  traits["alpha"] = args.alpha;
  traits["q_hat"] = std::isfinite(options.q_hat) ? Json(options.q_hat) : Json("inf");
  traits["q_hat_source"] = q_source;
  traits["options"] = options.ToJson();
  traits["summary"] = result.summary.ToJson();
  traits["checkpoint"] = checkpoint_path.string();
  WriteJsonFile(out / "traits.json", traits);
  const std::string text = fmt::format(
      "{}\nheight {:.4g} {} (unfiltered {:.4g}), hull volume {:.4g} {}^3, area {:.4g} {}^2\n"
      "wrote {}/plant.glb, plant.ply, plant_unfiltered.*, traits.json\n",
      result.summary.message, filtered.height, units, unfiltered.height, filtered.hull_volume, units,
      filtered.surface_area, units, out.string());
  PrintSummary(flags, traits, text);
  return kExitOk;
}

CommandRunner SetupMesh(CLI::App* app, const GlobalFlags& flags) {
  auto args = std::make_shared<MeshArgs>();
  app->add_option("project", args->project, "Project folder with model/checkpoint.bin")->required();
  app->add_option("--alpha", args->alpha, "Miscoverage level α of q̂(α)")->capture_default_str();
  app->add_option("--factor", args->factor, "Remove density where U_total > factor·q̂")->capture_default_str();
  app->add_flag("--no-filter", args->no_filter, "Do not filter (plant.* equals plant_unfiltered.*)");
  app->add_option("--resolution", args->resolution, "Grid points along the longest side")->capture_default_str();
  app->add_option("--iso", args->iso, "Density iso-level (unit-box units; 0: ln 2 / grid spacing)")->capture_default_str();
  app->add_option("--passes", args->passes, "MC-dropout passes per point")->capture_default_str();
  app->add_option("--cal", args->cal, "Calibration store (default: <project>/calibration)");
  app->add_option("--units", args->units, "Length unit of the world (default: mm for ROMI, else unknown)");
  app->add_option("--checkpoint", args->checkpoint, "Checkpoint (default: <project>/model/checkpoint.bin)");
  return [args, &flags]() { return RunMesh(*args, flags); };
}

}  // namespace

PLANTNERF_REGISTER_COMMAND(mesh, "mesh", "Uncertainty-filtered mesh (glb, PLY) and plant traits",
                           SetupMesh);

}  // namespace plantnerf::cli
