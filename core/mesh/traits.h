// Plant traits from a mesh: height along the up axis, convex-hull
// (canopy) volume, surface (leaf) area, bounding box, in the dataset's length unit (mm for ROMI
// scans, metres for synth plants; "unknown" otherwise), and the range between the filtered and
// the unfiltered mesh as a rough error bar.
//
// The up axis is either given, or estimated from the cameras: the normal of the plane that fits
// the camera centres best (the orbit plane of a scan around a plant), signed to agree with the
// cameras' mean up vector (−y of OpenCV camera axes, in world); EstimateUpAxis says which.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "core/geometry/triangle_mesh.h"
#include "core/util/json.h"

namespace plantnerf::mesh {

// The up axis and where it came from.
struct UpAxis {
  Eigen::Vector3d up_in_world = Eigen::Vector3d::UnitZ();  // unit vector
  std::string source = "given";  // "given", "camera orbit normal", "camera up vectors"
};

// Estimates the up axis from camera centres and their up vectors (both in world). With fewer
// than 3 centres, or centres (nearly) on a line, falls back to the mean up vector; with no cameras
// returns +z ("given").
UpAxis EstimateUpAxis(const std::vector<Eigen::Vector3d>& camera_centers_in_world,
                      const std::vector<Eigen::Vector3d>& camera_up_in_world);

// Traits of one mesh.
struct PlantTraits {
  double height = 0.0;          // extent along up (max − min of x·up), in `units`
  double hull_volume = 0.0;     // convex-hull (canopy) volume, in units³
  double surface_area = 0.0;    // sum of the face areas, in units²
  Eigen::Vector3d bbox_min_in_world = Eigen::Vector3d::Zero();  // axis-aligned bounding box
  Eigen::Vector3d bbox_max_in_world = Eigen::Vector3d::Zero();
  int64_t num_vertices = 0;     // mesh size
  int64_t num_faces = 0;
  int components = 0;           // connected components
  // JSON object with every field.
  Json ToJson() const;
};

// Computes the traits of `mesh` (an empty mesh gives zeros). World units times
// `units_per_world` give the reported units (1 when the world is already metric).
PlantTraits ComputeTraits(const TriangleMesh& mesh, const UpAxis& up, double units_per_world = 1.0);

// traits.json: units, up axis and its source, the filtered and unfiltered traits, and for each
// scalar trait the [min, max] range over the two.
Json TraitsReport(const PlantTraits& filtered, const PlantTraits& unfiltered, const UpAxis& up,
                  const std::string& units);

}  // namespace plantnerf::mesh
