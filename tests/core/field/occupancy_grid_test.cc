// The occupancy grid: policy (warm-up, EMA, threshold), the never-empty rule, state round trip.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/field/dual_head_field.h"
#include "core/field/occupancy_grid.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {

// A field whose density is a constant (set through the σ bias of the trunk's output layer).
std::unique_ptr<Field> ConstantDensityField(float raw_sigma) {
  Json config = {{"otype", "HashGridField"},
                 {"encoding", {{"n_levels", 2}, {"log2_hashmap_size", 10}, {"base_resolution", 4},
                               {"max_resolution", 8}, {"init_scale", 0.0}}},
                 {"trunk", {{"n_neurons", 8}}},
                 {"color_mlp", {{"n_neurons", 8}}}};
  auto field = MakeField(config, 1);
  auto* dh = dynamic_cast<DualHeadField*>(field.get());
  auto& p = dh->trunk().params()->values;
  const int out = dh->trunk().shape().output_dim;
  p[p.size() - out] = raw_sigma;  // σ = exp(raw) since the table is all zeros
  return field;
}

TEST(OccupancyGrid, DefaultOptionsAreValid) {
  std::string error;
  EXPECT_TRUE(OccupancyGridOptions().IsValid(&error)) << error;
  OccupancyGridOptions bad;
  bad.min_occupied_fraction = 0.0f;
  EXPECT_FALSE(bad.IsValid(&error));
  EXPECT_THROW(OccupancyGrid{bad}, UserError);
  const OccupancyGridOptions back = OccupancyGridOptions::FromJson(OccupancyGridOptions().ToJson(), "t");
  EXPECT_EQ(back.ToJson(), OccupancyGridOptions().ToJson());
}

TEST(OccupancyGrid, StartsFullAndWarmsUpDensely) {
  OccupancyGridOptions o;
  o.resolution = 16;
  o.warmup_updates = 3;
  OccupancyGrid grid(o);
  EXPECT_EQ(grid.NumOccupied(), 16 * 16 * 16);
  EXPECT_TRUE(grid.IsOccupied(0.5f, 0.5f, 0.5f));
  EXPECT_FALSE(grid.IsOccupied(1.5f, 0.5f, 0.5f));
  EXPECT_FALSE(grid.IsOccupied(NAN, 0.5f, 0.5f));
  auto empty = ConstantDensityField(-30.0f);
  for (int i = 0; i < 3; ++i) {
    grid.Update(*empty, i);
    EXPECT_EQ(grid.NumOccupied(), 16 * 16 * 16) << "warm-up keeps every cell";
  }
}

// A collapsing grid stalled training. With zero density everywhere the grid
// must keep at least min_occupied_fraction of its cells, forever.
TEST(OccupancyGrid, NeverEmpties) {
  OccupancyGridOptions o;
  o.resolution = 16;
  o.warmup_updates = 1;
  o.cells_per_update = 512;
  o.min_occupied_fraction = 0.02f;
  OccupancyGrid grid(o);
  auto empty = ConstantDensityField(-30.0f);
  const int64_t min_cells = static_cast<int64_t>(0.02f * 16 * 16 * 16);
  for (int i = 0; i < 40; ++i) {
    grid.Update(*empty, 100 + i);
    ASSERT_GE(grid.NumOccupied(), min_cells) << "update " << i;
  }
  grid.SetDensityEma(std::vector<float>(16 * 16 * 16, 0.0f));
  EXPECT_GE(grid.NumOccupied(), min_cells);
  grid.SetDensityEma(std::vector<float>(16 * 16 * 16, NAN));
  EXPECT_GE(grid.NumOccupied(), 1);
}

TEST(OccupancyGrid, ThresholdKeepsDenseRegions) {
  OccupancyGridOptions o;
  o.resolution = 16;
  o.density_threshold = 1.0f;
  OccupancyGrid grid(o);
  std::vector<float> ema(16 * 16 * 16, 0.0f);
  // A dense blob in one octant.
  for (int k = 0; k < 8; ++k)
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) ema[grid.CellIndex(i, j, k)] = 10.0f;
  grid.SetDensityEma(ema);
  EXPECT_EQ(grid.NumOccupied(), 512);
  EXPECT_TRUE(grid.IsOccupied(0.1f, 0.1f, 0.1f));
  EXPECT_FALSE(grid.IsOccupied(0.9f, 0.9f, 0.9f));
}

TEST(OccupancyGrid, UpdateTracksDensityAndDecays) {
  OccupancyGridOptions o;
  o.resolution = 8;
  o.warmup_updates = 0;
  o.cells_per_update = 8 * 8 * 8;  // every cell every update
  o.decay = 0.5f;
  o.density_threshold = 0.01f;
  OccupancyGrid grid(o);
  auto dense = ConstantDensityField(1.0f);  // σ = e
  grid.Update(*dense, 1);
  for (float v : grid.density_ema()) EXPECT_NEAR(v, std::exp(1.0f), 1e-5);
  EXPECT_EQ(grid.NumOccupied(), 512);
  auto empty = ConstantDensityField(-30.0f);
  grid.Update(*empty, 2);
  for (float v : grid.density_ema()) EXPECT_NEAR(v, 0.5f * std::exp(1.0f), 1e-5);
  const auto state = grid.GetState();
  OccupancyGrid copy(o);
  copy.SetState(state);
  EXPECT_EQ(copy.bits(), grid.bits());
  EXPECT_EQ(copy.NumOccupied(), grid.NumOccupied());
  EXPECT_EQ(copy.NumUpdates(), 2);
}

}  // namespace
}  // namespace plantnerf
