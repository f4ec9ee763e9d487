// PlantOnlyGrid keeps the largest connected blob of occupied cells (dilated) and drops floaters,
// so guidance renders see the plant and not fog elsewhere in the scene box.
#include "core/guidance/plant_region.h"

#include <gtest/gtest.h>

#include <vector>

namespace plantnerf::guidance {
namespace {

OccupancyGrid TwoBlobs() {
  OccupancyGridOptions o;
  o.resolution = 16;
  o.density_threshold = 1.0f;
  o.min_occupied_fraction = 1e-4f;
  OccupancyGrid grid(o);
  std::vector<float> ema(16 * 16 * 16, 0.0f);
  auto set = [&](int i, int j, int k) { ema[i + 16 * (j + 16 * k)] = 10.0f; };
  for (int k = 4; k < 8; ++k)  // plant: 4×4×4 = 64 cells
    for (int j = 4; j < 8; ++j)
      for (int i = 4; i < 8; ++i) set(i, j, k);
  set(13, 13, 13);  // floater: 2 cells, not touching the plant
  set(13, 13, 14);
  grid.SetDensityEma(ema);
  return grid;
}

TEST(PlantOnlyGrid, KeepsTheLargestComponentAndDropsFloaters) {
  const OccupancyGrid grid = TwoBlobs();
  ASSERT_EQ(grid.NumOccupied(), 66);
  const OccupancyGrid plant = PlantOnlyGrid(grid, /*dilation=*/0);
  EXPECT_EQ(plant.NumOccupied(), 64);
  EXPECT_TRUE(plant.IsCellOccupied(5, 5, 5));
  EXPECT_FALSE(plant.IsCellOccupied(13, 13, 13));
  const OccupancyGrid dilated = PlantOnlyGrid(grid, 1);
  EXPECT_EQ(dilated.NumOccupied(), 6 * 6 * 6);
  EXPECT_TRUE(dilated.IsCellOccupied(3, 3, 3));
  EXPECT_FALSE(dilated.IsCellOccupied(13, 13, 13));
  EXPECT_FALSE(dilated.IsCellOccupied(2, 2, 2));
}

TEST(PlantOnlyGrid, EmptyGridIsReturnedUnchanged) {
  OccupancyGridOptions o;
  o.resolution = 8;
  OccupancyGrid grid(o);
  grid.SetState({std::vector<float>(512, 0.0f), std::vector<uint64_t>(8, 0ull), 0});
  EXPECT_EQ(PlantOnlyGrid(grid).NumOccupied(), 0);
}

}  // namespace
}  // namespace plantnerf::guidance
