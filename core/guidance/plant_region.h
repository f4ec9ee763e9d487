// The plant's part of an occupancy grid, for guidance renders (issue 7): the largest
// 26-connected component of occupied cells, dilated by `dilation` cells. Virtual views rendered
// through this grid integrate only the plant, not floaters or background fog elsewhere in the
// scene box (which otherwise fill views from directions the training cameras never looked
// along, and dominate their U_ep).
#pragma once

#include "core/field/occupancy_grid.h"

namespace plantnerf::guidance {

// A copy of `grid` whose occupied cells are the largest component (dilated). With no occupied
// cell the copy equals the input.
OccupancyGrid PlantOnlyGrid(const OccupancyGrid& grid, int dilation = 1);

}  // namespace plantnerf::guidance
