#include "core/pipeline/mesh_stage.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include <fmt/format.h>

#include "core/conformal/calibration_store.h"
#include "core/io/dataset.h"
#include "core/io/mask_io.h"
#include "core/mesh/footprint.h"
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

Json BoxJson(const AlignedBox& b) {
  if (b.IsEmpty()) return nullptr;
  return {{"min", {b.min.x(), b.min.y(), b.min.z()}}, {"max", {b.max.x(), b.max.y(), b.max.z()}}};
}

// Extent of a box along a unit direction.
double ExtentAlong(const AlignedBox& b, const Eigen::Vector3d& up) {
  return b.Size().cwiseProduct(up.cwiseAbs()).sum();
}
}  // namespace

std::vector<mesh::MaskedView> LoadMaskedViews(const fs::path& project, Dataset dataset) {
  const project::ProjectLayout layout(project);
  if (fs::exists(layout.MasksIndexFile())) {
    for (DatasetFrame& f : dataset.frames) f.mask_path.clear();
    AttachMaskFolder(&dataset, layout.MasksDir(), /*overwrite=*/true);
  }
  std::vector<mesh::MaskedView> views;
  for (size_t i = 0; i < dataset.frames.size(); ++i) {
    const DatasetFrame& f = dataset.frames[i];
    mesh::MaskedView v;
    v.camera = dataset.camera(i);
    v.cam_from_world = f.cam_from_world;
    if (!f.mask_path.empty()) {
      try {
        v.mask = LoadMaskFile(f.mask_path, f.mask_marks_background);
      } catch (const UserError& e) {
        LogWarning("mesh: the mask of frame {} is not used: {}", f.name, e.what());
      }
    }
    views.push_back(std::move(v));
  }
  return views;
}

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
  if (resolution != 0 && (resolution < 16 || resolution > 1024)) return FailValidation(error, fmt::format("--resolution {} out of range, expected 0 (automatic) or 16…1024", resolution));
  if (!(voxel_factor > 0) || !std::isfinite(voxel_factor)) return FailValidation(error, fmt::format("--voxel-factor {} must be a finite number > 0", voxel_factor));
  if (!hull.IsValid(error)) return false;
  if (!(iso >= 0) || !std::isfinite(iso)) return FailValidation(error, fmt::format("--iso {} must be ≥ 0", iso));
  if (!(connected_fraction >= 0 && connected_fraction <= 1)) return FailValidation(error, fmt::format("--connected-fraction {} must be in [0, 1]", connected_fraction));
  if (!(connected_height >= 0 && connected_height <= 1)) return FailValidation(error, fmt::format("--connected-height {} must be in [0, 1]", connected_height));
  if (!(max_outside_fraction >= 0 && max_outside_fraction <= 1)) return FailValidation(error, fmt::format("--max-outside {} must be in [0, 1]", max_outside_fraction));
  if (passes < 2) return FailValidation(error, fmt::format("--passes {} too small, expected ≥ 2", passes));
  return true;
}

Json MeshStageOptions::ToJson() const {
  return {{"checkpoint", checkpoint}, {"cal", cal},       {"units", units},
          {"alpha", alpha},           {"factor", factor}, {"filter_rule", filter_rule},
          {"color_tolerance", color_tolerance}, {"filter", filter}, {"resolution", resolution},
          {"voxel_factor", voxel_factor}, {"use_masks", use_masks}, {"hull", hull.ToJson()},
          {"iso", iso},               {"connected_fraction", connected_fraction},
          {"connected_height", connected_height}, {"max_outside_fraction", max_outside_fraction},
          {"passes", passes}};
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
  // The plant box: the masks' visual hull inside the scene box, else the occupied cells' box.
  const AlignedBox scene_box(model.box.min_in_world.cast<double>(),
                             (model.box.min_in_world + Eigen::Vector3f::Constant(model.box.scale)).cast<double>());
  std::vector<mesh::MaskedView> views;
  if (loaded.dataset) views = LoadMaskedViews(project, *loaded.dataset);
  const int masked = static_cast<int>(std::count_if(views.begin(), views.end(), [](const mesh::MaskedView& v) { return !v.mask.empty(); }));
  // Every mask's distance transform once, for the hull, each rung of the iso ladder and the traits.
  const std::vector<mesh::PreparedMaskView> prepared = mesh::PrepareMaskViews(views, pool);
  std::string box_source = "occupancy", box_note;
  auto hull = std::make_shared<mesh::VisualHull>();
  if (args.use_masks && masked > 0) {
    *hull = mesh::ComputeVisualHull(prepared, scene_box, args.hull, pool);
    if (hull->ok) {
      box_source = "visual_hull";
      options.region_in_world = hull->plant_box;
      options.keep_in_world = [hull](const Eigen::Vector3f& x) { return hull->Contains(x.cast<double>()); };
      box_note = fmt::format("visual hull of {} masked views, {} fine cells of {:.4g}",
                             hull->views_with_masks, hull->fine_plant_cells, hull->cell);
    } else {
      box_note = hull->reason;
      LogWarning("mesh: {}: meshing the occupancy grid's box instead", hull->reason);
    }
  } else {
    box_note = !args.use_masks ? "masks not used (--no-masks)" : "no frame has a plant mask";
    if (args.use_masks) LogWarning("mesh: {}: meshing the occupancy grid's box instead", box_note);
  }
  if (box_source == "occupancy") {
    Eigen::Vector3f lo = Eigen::Vector3f::Zero(), hi = Eigen::Vector3f::Ones();
    if (!model.grid || mesh::OccupiedRegion(*model.grid, &lo, &hi)) {
      options.region_in_world = AlignedBox(model.box.ToWorld(lo).cast<double>(), model.box.ToWorld(hi).cast<double>());
    }
  }
  // The automatic iso wants one component as tall as the hull's plant (90 % of it).
  options.up_in_world = up.up_in_world.cast<float>();
  if (box_source == "visual_hull") {
    options.connected_height = args.connected_height * ExtentAlong(hull->plant_cells_box, up.up_in_world);
  }
  // ... and no rung whose surface the masks disown.
  if (args.use_masks && masked > 0 && args.max_outside_fraction < 1) {
    options.max_outside_fraction = args.max_outside_fraction;
    options.outside_fraction = [&prepared, pool](const std::vector<Eigen::Vector3f>& vertices) {
      return mesh::VerticesOutsideMasks(vertices, prepared, 2.0, pool).Fraction();
    };
  }
  // The voxel: the explicit resolution, else the training pixel's footprint at the plant.
  std::string voxel_rule = fmt::format("--resolution {}", args.resolution);
  options.resolution = args.resolution > 0 ? args.resolution : 192;
  if (args.resolution == 0) {
    std::vector<Camera> cameras;
    std::vector<Rigid3> poses;
    if (loaded.dataset) {
      for (size_t i = 0; i < loaded.dataset->frames.size(); ++i) {
        cameras.push_back(loaded.dataset->camera(i));
        poses.push_back(loaded.dataset->frames[i].cam_from_world);
      }
    }
    const int downscale = std::max(1, loaded.trained.data_options.downscale);
    const Eigen::Vector3d centre = options.region_in_world.IsEmpty() ? scene_box.Center() : options.region_in_world.Center();
    const double footprint = mesh::MedianPixelFootprint(cameras, poses, centre, downscale);
    if (footprint > 0) {
      options.voxel_size = args.voxel_factor * footprint;
      voxel_rule = fmt::format("{} × the training pixel at the plant ({:.4g}, downscale {})", args.voxel_factor,
                               footprint, downscale);
    } else {
      voxel_rule = "no cameras: 192 points along the longest side";
    }
  }
  options.iso = args.iso;
  options.connected_fraction = args.connected_fraction;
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
  traits["voxel_rule"] = voxel_rule;
  traits["grid_note"] = result.summary.grid_note;
  traits["units"] = units;
  traits["plant_box"] = BoxJson(options.region_in_world);
  traits["box_source"] = box_source;
  traits["box_note"] = box_note;
  traits["hull"] = hull->ToJson();
  // How much of the mesh the masks disown, and how much of the plant box's height it spans.
  Json outside = nullptr;
  if (masked > 0) {
    const mesh::OutsideMasksSummary o = mesh::VerticesOutsideMasks(result.filtered.vertices, prepared, 2.0, pool);
    outside = o.Fraction();
    traits["vertices_seen_by_masks"] = o.vertices;
  }
  traits["vertices_outside_masks_fraction"] = outside;
  // The plant's own extent: the hull's plant cells (without the margin), else the meshed box.
  const AlignedBox& plant_extent = box_source == "visual_hull" ? hull->plant_cells_box : options.region_in_world;
  const double box_height = plant_extent.IsEmpty() ? 0.0 : ExtentAlong(plant_extent, up.up_in_world);
  traits["plant_height_of_box"] = box_height;
  const double height_fraction = box_height > 0 ? s.filtered.height / box_height : 0.0;
  traits["height_fraction_of_plant_box"] = height_fraction;
  WriteJsonFile(layout.TraitsFile(), traits);
  s.report = std::move(traits);
  s.message = fmt::format(
      "{}\nplant box from {} ({}); voxel {:.4g} {} ({})\n"
      "{} component(s), the largest with {:.1f} % of the faces; {} of the vertices outside the masks; "
      "height {:.1f} % of the plant's ({} along up)\n"
      "height {:.4g} {} (unfiltered {:.4g}), hull volume {:.4g} {}^3, area {:.4g} {}^2\n"
      "wrote {}/plant.glb, plant.ply, plant_unfiltered.*, traits.json\n",
      result.summary.message, box_source, box_note, result.summary.voxel_size, units, voxel_rule, components,
      100.0 * largest_fraction, outside.is_null() ? std::string("— (no masks)") : fmt::format("{:.2f} %", 100.0 * outside.get<double>()),
      100.0 * height_fraction, box_source == "visual_hull" ? "the hull's plant cells" : "the occupancy box", s.filtered.height, units,
      s.unfiltered.height, s.filtered.hull_volume, units, s.filtered.surface_area, units,
      s.out_dir.string());
  return s;
}

}  // namespace plantnerf::pipeline
