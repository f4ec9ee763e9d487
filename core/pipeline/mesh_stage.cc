#include "core/pipeline/mesh_stage.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/conformal/calibration_store.h"
#include "core/io/dataset.h"
#include "core/mesh/mesh_export.h"
#include "core/mesh/mesh_topology.h"
#include "core/model/checkpoint.h"
#include "core/model/model_loading.h"
#include "core/project/layout.h"
#include "core/project/project_model.h"
#include "core/util/logging.h"

namespace plantnerf::pipeline {
namespace fs = std::filesystem;

namespace {
Json FiniteOrInf(double v) { return std::isfinite(v) ? Json(v) : Json("inf"); }
}  // namespace

bool MeshStageOptions::IsValid(std::string* error) const {
  if (!(alpha > 0 && alpha < 1)) return FailValidation(error, fmt::format("--alpha {} out of range, expected in (0, 1)", alpha));
  if (!(factor > 0) || !std::isfinite(factor)) return FailValidation(error, fmt::format("--factor {} must be a finite number > 0", factor));
  mesh::FilterRule rule;
  if (!mesh::ParseFilterRule(filter_rule, &rule)) {
    return FailValidation(error, fmt::format("--filter-rule \"{}\" unknown, expected halfwidth or paper", filter_rule));
  }
  if (!(color_tolerance > 0) || !std::isfinite(color_tolerance)) {
    return FailValidation(error, fmt::format("--tau {} must be a finite number > 0", color_tolerance));
  }
  if (resolution < 16 || resolution > 1024) return FailValidation(error, fmt::format("--resolution {} out of range, expected 16…1024", resolution));
  if (!(iso >= 0) || !std::isfinite(iso)) return FailValidation(error, fmt::format("--iso {} must be ≥ 0", iso));
  if (passes < 2) return FailValidation(error, fmt::format("--passes {} too small, expected ≥ 2", passes));
  return true;
}

Json MeshStageOptions::ToJson() const {
  return {{"checkpoint", checkpoint}, {"cal", cal},       {"units", units},
          {"alpha", alpha},           {"factor", factor}, {"filter_rule", filter_rule},
          {"color_tolerance", color_tolerance}, {"filter", filter}, {"resolution", resolution},
          {"iso", iso},               {"passes", passes}};
}

Json MeshStageSummary::ToJson() const { return report; }

MeshStageSummary RunMeshStage(const fs::path& project, const MeshStageOptions& args, ThreadPool* pool) {
  std::string error;
  if (!args.IsValid(&error)) throw UserError("mesh", error);
  const project::ProjectLayout layout(project);
  project::ProjectModelOptions load;
  load.checkpoint = args.checkpoint;
  load.pool = pool;
  load.require_data = false;
  load.units = args.units;
  project::ProjectModel loaded = project::LoadProjectModel(layout, load);
  const fs::path& checkpoint_path = loaded.checkpoint;
  model::LoadedModel& model = loaded.trained.model;
  // Cameras (up axis, view directions) from the dataset the model was trained on.
  const std::vector<Eigen::Vector3d>& centers = loaded.camera_centers_in_world;
  const std::string& units = loaded.units;
  const mesh::UpAxis& up = loaded.up;

  mesh::MeshOptions options;
  options.resolution = args.resolution;
  options.iso = args.iso;
  options.mc_passes = args.passes;
  options.filter_factor = args.factor;
  options.filter = args.filter;
  mesh::ParseFilterRule(args.filter_rule, &options.filter_rule);
  options.color_tolerance = args.color_tolerance;
  // Colour and uncertainty averaged over up to four training viewing directions.
  const Eigen::Vector3f centre = model.box.ToWorld(Eigen::Vector3f::Constant(0.5f));
  for (size_t i = 0; i < centers.size() && options.view_directions.size() < 4;
       i += std::max<size_t>(1, centers.size() / 4)) {
    options.view_directions.push_back((centre - centers[i].cast<float>()).normalized());
  }
  std::string q_source = "none";
  if (options.filter) {
    const fs::path cal = args.cal.empty() ? layout.CalibrationDir() : fs::path(args.cal);
    if (fs::exists(cal / "calibration.json") || !args.cal.empty()) {
      const conformal::CalibrationStore store = conformal::LoadCalibrationStore(cal);
      options.q_hat = store.Quantile().Quantile(args.alpha);
      options.epsilon = store.metadata.epsilon;
      q_source = cal.string();
      if (!std::isfinite(options.q_hat)) {
        LogWarning("q̂(α={}) is infinite ({} calibration scores are too few): nothing is filtered", args.alpha, store.metadata.n);
      }
    } else {
      LogWarning("no calibration store at {} (run plantnerf calibrate, or pass --cal): the mesh is not filtered", cal.string());
    }
  }
  const mesh::MeshResult result = mesh::ExtractMesh(*model.field, model.grid.get(), model.box, options);

  MeshStageSummary s;
  s.mesh = result.summary;
  s.filtered = mesh::ComputeTraits(result.filtered, up);
  s.unfiltered = mesh::ComputeTraits(result.unfiltered, up);
  s.units = units;
  s.q_hat = options.q_hat;
  s.q_hat_source = q_source;
  s.out_dir = layout.MeshDir();
  mesh::MeshExportOptions exp;
  exp.units = units;
  exp.up_axis = fmt::format("[{:.4f}, {:.4f}, {:.4f}] ({})", up.up_in_world.x(), up.up_in_world.y(),
                            up.up_in_world.z(), up.source);
  exp.extras = {{"alpha", args.alpha}, {"q_hat", FiniteOrInf(options.q_hat)},
                {"filter_factor", args.factor}, {"filter_rule", args.filter_rule},
                {"color_tolerance", args.color_tolerance}, {"filtered", true}};
  mesh::WriteMeshFiles(s.out_dir, "plant", result.filtered, exp);
  exp.extras["filtered"] = false;
  mesh::WriteMeshFiles(s.out_dir, "plant_unfiltered", result.unfiltered, exp);
  Json traits = mesh::TraitsReport(s.filtered, s.unfiltered, up, units);
  traits["alpha"] = args.alpha;
  traits["q_hat"] = FiniteOrInf(options.q_hat);
  traits["q_hat_source"] = q_source;
  traits["options"] = options.ToJson();
  traits["summary"] = result.summary.ToJson();
  traits["checkpoint"] = checkpoint_path.string();
  // How whole the plant is: one component holding nearly every face is one plant, not fragments.
  int components = 0;
  const std::vector<int> component_of = mesh::FaceComponents(result.filtered, &components);
  std::vector<int64_t> faces_per(static_cast<size_t>(components), 0);
  for (int c : component_of) ++faces_per[static_cast<size_t>(c)];
  const int64_t largest = faces_per.empty() ? 0 : *std::max_element(faces_per.begin(), faces_per.end());
  traits["components"] = components;
  const double largest_fraction =
      component_of.empty() ? 0.0 : static_cast<double>(largest) / static_cast<double>(component_of.size());
  traits["largest_component_face_fraction"] = largest_fraction;
  traits["voxel_size"] = result.summary.voxel_size;
  WriteJsonFile(layout.TraitsFile(), traits);
  s.report = std::move(traits);
  s.message = fmt::format(
      "{}\nvoxel {:.4g} {}; {} component(s), the largest with {:.1f} % of the faces\n"
      "height {:.4g} {} (unfiltered {:.4g}), hull volume {:.4g} {}^3, area {:.4g} {}^2\n"
      "wrote {}/plant.glb, plant.ply, plant_unfiltered.*, traits.json\n",
      result.summary.message, result.summary.voxel_size, units, components,
      100.0 * largest_fraction, s.filtered.height, units,
      s.unfiltered.height, s.filtered.hull_volume, units, s.filtered.surface_area, units,
      s.out_dir.string());
  return s;
}

}  // namespace plantnerf::pipeline
