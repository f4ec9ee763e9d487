#include "core/project/project_model.h"

#include "core/geometry/rigid3.h"

namespace plantnerf::project {

std::string DatasetUnits(const Dataset& dataset) {
  if (!dataset.units.empty() && dataset.units != "unknown") return dataset.units;
  if (dataset.source_format == "romi") return "mm";
  return "unknown";
}

ProjectModel LoadProjectModel(const ProjectLayout& layout, const ProjectModelOptions& options) {
  ProjectModel p;
  p.checkpoint = options.checkpoint.empty() ? layout.CheckpointFile() : options.checkpoint;
  p.trained = model::LoadTrainedModel(p.checkpoint, options.pool, options.require_data);
  if (options.load_dataset && p.trained.has_data) {
    LoadDatasetOptions load;
    load.check_images_exist = false;
    load.check_image_size = false;
    p.dataset = LoadDataset(p.trained.dataset, load);
    for (const DatasetFrame& frame : p.dataset->frames) {
      p.camera_centers_in_world.push_back(CameraCenterInWorld(frame.cam_from_world));
      p.camera_ups_in_world.push_back(frame.cam_from_world.rotation.conjugate() *
                                      Eigen::Vector3d(0, -1, 0));
    }
  }
  p.up = mesh::EstimateUpAxis(p.camera_centers_in_world, p.camera_ups_in_world);
  p.units = !options.units.empty() ? options.units
            : p.dataset                ? DatasetUnits(*p.dataset)
                                       : "unknown";
  return p;
}

}  // namespace plantnerf::project
