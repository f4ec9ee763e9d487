#include "core/pipeline/guide_stage.h"

#include <algorithm>

#include <fmt/format.h>

#include "core/field/occupancy_grid.h"
#include "core/guidance/guidance_map.h"
#include "core/guidance/plant_region.h"
#include "core/io/dataset.h"
#include "core/mesh/traits.h"
#include "core/model/checkpoint.h"
#include "core/model/model_loading.h"
#include "core/project/layout.h"
#include "core/project/project_model.h"

namespace plantnerf::pipeline {
namespace fs = std::filesystem;


bool GuideStageOptions::IsValid(std::string* error) const {
  std::string e;
  if (!guidance.IsValid(&e) || !view.IsValid(&e) || !coverage.IsValid(&e)) {
    if (error) *error = e;
    return false;
  }
  return true;
}

Json GuideStageOptions::ToJson() const {
  const auto& g = guidance;
  return {{"checkpoint", checkpoint},
          {"azimuth_bins", g.azimuth_bins},
          {"elevation_bins", g.elevation_bins},
          {"min_elevation_deg", g.min_elevation_deg},
          {"max_elevation_deg", g.max_elevation_deg},
          {"image_size", g.image_size},
          {"horizontal_fov_deg", g.horizontal_fov_deg},
          {"distance_scale", g.distance_scale},
          {"epistemic_factor", g.epistemic_factor},
          {"aleatoric_factor", g.aleatoric_factor},
          {"top_k", g.top_k},
          {"mc_passes", view.mc_passes},
          {"min_opacity", view.min_opacity},
          {"rank_by", guidance::EpistemicScoreName(g.rank_by)},
          {"coverage_film_more_deg", g.coverage_film_more_deg},
          {"coverage_max_cameras", coverage.max_cameras},
          {"coverage_depth_map_size", coverage.depth_map_size},
          {"coverage_depth_tolerance", coverage.depth_tolerance}};
}

Json GuideStageSummary::ToJson() const { return report; }

GuideStageSummary RunGuideStage(const fs::path& project, const GuideStageOptions& args, ThreadPool* pool) {
  std::string error;
  if (!args.IsValid(&error)) throw UserError("guide", error);
  const project::ProjectLayout layout(project);
  project::ProjectModelOptions load;
  load.checkpoint = args.checkpoint;
  load.pool = pool;
  project::ProjectModel loaded = project::LoadProjectModel(layout, load);
  const fs::path& checkpoint_path = loaded.checkpoint;
  model::LoadedModel& model = loaded.trained.model;
  const Dataset& dataset = *loaded.dataset;
  GuideStageSummary s;
  guidance::GuidanceScene& scene = s.scene;
  std::vector<guidance::CoverageCamera> cameras;
  for (size_t i = 0; i < dataset.frames.size(); ++i) {
    cameras.push_back({dataset.camera(i), dataset.frames[i].cam_from_world});
  }
  scene.training_centers_in_world = loaded.camera_centers_in_world;
  const mesh::UpAxis& up = loaded.up;
  scene.up_in_world = up.up_in_world;
  scene.units = loaded.units;
  // Guidance renders integrate the plant only (the occupied component where the cameras look), not
  // floaters or background fog elsewhere in the scene box (guidance/plant_region.h). The virtual
  // cameras look at the centre of that component's box (of all occupied cells when it is empty).
  std::vector<Rigid3> poses;
  for (const auto& c : cameras) poses.push_back(c.cam_from_world);
  const guidance::PlantRegion plant = guidance::FindPlantRegion(*model.grid, model.box, poses);
  const OccupancyGrid& plant_grid = plant.grid;
  const Eigen::Vector3d& look_at_in_world = plant.look_at_in_world;
  scene.plant_center_in_world = plant.center_in_world;
  model::ModelView view = model.View();
  view.grid = &plant_grid;
  // The coverage angle tests visibility against the dataset cameras' depth maps through the same
  // plant-only field (every frame of the dataset, held-out ones included: they were filmed).
  const guidance::ViewCoverage coverage(view, cameras, args.coverage, pool);
  s.guidance = guidance::ComputeGuidance(scene, args.guidance,
                                         guidance::FieldViewUncertainty(view, args.view, pool, &coverage));
  const guidance::Guidance& g = s.guidance;
  Json json = g.ToJson(scene, args.guidance);
  json["up_axis_source"] = up.source;
  json["checkpoint"] = checkpoint_path.string();
  json["mc_passes"] = args.view.mc_passes;
  json["image_size"] = args.guidance.image_size;
  json["coverage_cameras"] = coverage.NumCameras();
  json["cameras_look_at_in_world"] = {look_at_in_world.x(), look_at_in_world.y(), look_at_in_world.z()};
  json["plant_grid_cells"] = plant_grid.NumOccupied();
  json["occupied_cells"] = model.grid->NumOccupied();
  s.json_path = layout.GuidanceFile();
  s.map_path = layout.GuidanceImageFile();
  WriteJsonFile(s.json_path, json);
  guidance::WriteGuidanceMap(s.map_path, g, scene, args.guidance);
  s.report = std::move(json);
  std::string text = g.message + "\n";
  for (int r = 0; r < std::min<int>(args.guidance.top_k, g.ranking.size()); ++r) {
    const auto& b = g.bins[g.ranking[r]];
    text += fmt::format("  {}. azimuth {:5.1f}°, elevation {:5.1f}°: coverage angle {:.1f}°, U_ep {:.4g}, "
                        "U_al {:.4g}, {} training cameras — {}\n",
                        r + 1, b.azimuth_deg, b.elevation_deg, b.uncertainty.coverage_deg,
                        b.uncertainty.mean_u_ep, b.uncertainty.mean_u_al, b.training_cameras, b.advice);
  }
  text += fmt::format("wrote {} and {}\n", s.json_path.string(), s.map_path.string());
  s.message = std::move(text);
  return s;
}

}  // namespace plantnerf::pipeline
