// The plant's part of an occupancy grid, for guidance renders: one 26-connected component of
// occupied cells, dilated. Virtual views rendered through this grid integrate only the plant, not
// floaters or background fog elsewhere in the scene box (which otherwise fill views from
// directions the training cameras never looked along, and dominate their U_ep).
//
// Which component is the plant: a capture orbits the plant, so the cameras' optical axes meet
// near it. The plant is the component nearest to that look-at point, among the components that
// are not tiny floaters. The largest component alone is not enough: on a white-background capture
// trained with the `fast` preset the largest component can be a sheet of background fog along a
// face of the scene box, larger than the plant (on the demo plant a fog sheet on the box's y = max
// face, with the plant in the middle), and every virtual view then misses the plant.
#pragma once

#include <Eigen/Core>

#include <optional>
#include <string>
#include <vector>

#include "core/field/occupancy_grid.h"
#include "core/geometry/rigid3.h"
#include "core/volume/sampling.h"

namespace plantnerf::guidance {

// Options of the plant component.
struct PlantRegionOptions {
  int dilation = 1;                      // cells added around the component (≥ 0)
  double min_component_fraction = 0.02;  // smaller components (× the largest's cells) are floaters, [0, 1]

  // Checks dilation ≥ 0 and the fraction in [0, 1]; writes what is wrong to `error`.
  bool IsValid(std::string* error) const;
};

// A copy of `grid` whose occupied cells are the LARGEST component (dilated). With no occupied
// cell the copy equals the input. Prefer the hinted overload when cameras are known.
OccupancyGrid PlantOnlyGrid(const OccupancyGrid& grid, int dilation = 1);

// A copy of `grid` whose occupied cells are the component nearest to `hint_in_unit` (unit-box
// coordinates; distance from the hint to the nearest cell centre of the component) among the
// components with ≥ min_component_fraction × the largest component's cells; equal distances go
// to the larger component. Dilated by options.dilation. With no occupied cell the copy equals the
// input. UserError for invalid options.
OccupancyGrid PlantOnlyGrid(const OccupancyGrid& grid, const Eigen::Vector3f& hint_in_unit,
                            const PlantRegionOptions& options = {});

// The world point nearest, in least squares, to the optical axes (+z of each camera, OpenCV
// axes) of the cameras: where a capture around a plant looks. nullopt with fewer than 2 cameras
// or when the axes are (nearly) parallel, so that no such point is defined.
std::optional<Eigen::Vector3d> LookAtPointInWorld(const std::vector<Rigid3>& cams_from_world);

// Centre of the bounding box of the occupied cells, in unit-box coordinates; nullopt when no
// cell is occupied.
std::optional<Eigen::Vector3f> OccupiedBoxCenterInUnit(const OccupancyGrid& grid);

// The plant of a trained model for guidance renders.
struct PlantRegion {
  OccupancyGrid grid;                       // plant-only copy of the model's grid
  Eigen::Vector3d look_at_in_world;         // the hint used (cameras' look-at point, or fallback)
  Eigen::Vector3d center_in_world;          // centre of `grid`'s occupied box: the views' target
};

// The plant region of `grid` (scene box `box`) seen by cameras `cams_from_world`: PlantOnlyGrid
// hinted by LookAtPointInWorld (the occupied cells' box centre when the cameras define no
// look-at point, the unit-box centre when nothing is occupied either).
PlantRegion FindPlantRegion(const OccupancyGrid& grid, const SceneBox& box,
                            const std::vector<Rigid3>& cams_from_world,
                            const PlantRegionOptions& options = {});

}  // namespace plantnerf::guidance
