// Guidance on a demo-like scene without training: a small plant in the middle of the scene box
// and a LARGER occupied cap of background fog along the box's top face (what `fast` learns behind
// a white-background capture: on the scripts/demo plant the largest occupied component was a fog
// sheet on a face of the box). Training cameras ring the plant at 25° elevation.
// The previous rule — keep the largest occupied component, aim at the centre of all occupied
// cells — keeps the fog and drops the plant, and the demo's 36 virtual views saw no plant pixel
// (coverage 0°, U_ep 0, "inf× the median"). The plant region now is the component nearest to
// where the cameras look (plant_region.h); every virtual view must see the plant.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/guidance/field_view_uncertainty.h"
#include "core/guidance/guidance.h"
#include "core/guidance/plant_region.h"
#include "core/guidance/view_coverage.h"
#include "tests/core/mesh/analytic_field.h"

namespace plantnerf::guidance {
namespace {

constexpr int kGrid = 32;

// The scene: world = unit box. Plant ball at (0.5, 0.5, 0.35), radius 0.08; fog: the part inside
// the box of a ball centred above the top face (z = 1.1, radius 0.3), a cap 0.2 thick and ≈ 14×
// the plant's volume. The fog's colour varies with the dropout pass, as fog does.
testing::AnalyticField DemoLikeField() {
  testing::AnalyticField field;
  field.plant_center = Eigen::Vector3f(0.5f, 0.5f, 0.35f);
  field.plant_radius = 0.08f;
  field.floater_center = Eigen::Vector3f(0.5f, 0.5f, 1.1f);
  field.floater_radius = 0.3f;
  return field;
}

OccupancyGrid GridFor(const testing::AnalyticField& field) {
  OccupancyGridOptions o;
  o.resolution = kGrid;
  OccupancyGrid grid(o);
  std::vector<float> ema(kGrid * kGrid * kGrid);
  for (int k = 0; k < kGrid; ++k)
    for (int j = 0; j < kGrid; ++j)
      for (int i = 0; i < kGrid; ++i) {
        const float x[3] = {(i + 0.5f) / kGrid, (j + 0.5f) / kGrid, (k + 0.5f) / kGrid};
        ema[i + kGrid * (j + kGrid * k)] = field.Density(x);
      }
  grid.SetDensityEma(ema);
  return grid;
}

// 24 training cameras on a ring at 25° elevation, distance 0.35, looking at the plant.
std::vector<Rigid3> RingCameras(const Eigen::Vector3d& plant) {
  std::vector<Rigid3> cams;
  for (int i = 0; i < 24; ++i) {
    const Eigen::Vector3d dir = BinDirection(Eigen::Vector3d::UnitZ(), 15.0 * i, 25.0);
    cams.push_back(LookAtCamFromWorld(plant + 0.35 * dir, plant, Eigen::Vector3d::UnitZ()));
  }
  return cams;
}

bool Occupied(const OccupancyGrid& grid, const Eigen::Vector3f& x) {
  return grid.IsOccupied(x.x(), x.y(), x.z());
}

TEST(DemoPlantGuidance, LookAtPointOfARingIsThePlant) {
  const Eigen::Vector3d plant(0.5, 0.5, 0.35);
  const auto p = LookAtPointInWorld(RingCameras(plant));
  ASSERT_TRUE(p.has_value());
  EXPECT_LT((*p - plant).norm(), 1e-9);
  // One camera, or parallel axes: no look-at point.
  EXPECT_FALSE(LookAtPointInWorld({RingCameras(plant)[0]}).has_value());
  const std::vector<Rigid3> parallel = {Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, 0)),
                                        Rigid3(Eigen::Quaterniond::Identity(), Eigen::Vector3d(1, 0, 0))};
  EXPECT_FALSE(LookAtPointInWorld(parallel).has_value());
}

TEST(DemoPlantGuidance, PlantRegionIsThePlantNotTheLargerFog) {
  const testing::AnalyticField field = DemoLikeField();
  const OccupancyGrid grid = GridFor(field);
  const Eigen::Vector3f plant(0.5f, 0.5f, 0.35f), fog(0.5f, 0.5f, 0.95f);
  ASSERT_TRUE(Occupied(grid, plant));
  ASSERT_TRUE(Occupied(grid, fog));
  // The previous rule keeps the fog: it is the largest component.
  const OccupancyGrid largest = PlantOnlyGrid(grid);
  EXPECT_TRUE(Occupied(largest, fog));
  EXPECT_FALSE(Occupied(largest, plant));
  // The camera-hinted region keeps the plant and drops the fog.
  SceneBox box;
  const PlantRegion region = FindPlantRegion(grid, box, RingCameras(plant.cast<double>()));
  EXPECT_TRUE(Occupied(region.grid, plant));
  EXPECT_FALSE(Occupied(region.grid, fog));
  EXPECT_LT((region.center_in_world - plant.cast<double>()).norm(), 1.5 / kGrid);
  EXPECT_LT(region.grid.NumOccupied(), largest.NumOccupied());
}

TEST(DemoPlantGuidance, EveryVirtualViewSeesThePlant) {
  testing::AnalyticField field = DemoLikeField();
  const OccupancyGrid grid = GridFor(field);
  const Eigen::Vector3d plant(0.5, 0.5, 0.35);
  const std::vector<Rigid3> poses = RingCameras(plant);
  const PlantRegion region = FindPlantRegion(grid, SceneBox{}, poses);
  model::ModelView view;
  view.field = &field;
  view.grid = &region.grid;
  view.sampling.march.step_size = 1.7320508f / 256.0f;
  view.background[0] = view.background[1] = view.background[2] = 1.0f;
  std::vector<CoverageCamera> cameras;
  GuidanceScene scene;
  for (const Rigid3& p : poses) {
    cameras.push_back({Camera::Pinhole(48, 48, 50.0, 50.0, 24.0, 24.0), p});
    scene.training_centers_in_world.push_back(CameraCenterInWorld(p));
  }
  scene.plant_center_in_world = region.center_in_world;
  CoverageOptions coverage_options;
  coverage_options.depth_map_size = 32;
  const ViewCoverage coverage(view, cameras, coverage_options);
  GuidanceOptions options;  // 12 × 3 bins, 32 px, as the demo
  FieldViewOptions view_options;
  view_options.mc_passes = 3;
  const Guidance g =
      ComputeGuidance(scene, options, FieldViewUncertainty(view, view_options, nullptr, &coverage));
  ASSERT_EQ(g.bins.size(), 36u);
  EXPECT_EQ(g.empty_views, 0) << g.message;
  int total_cameras = 0;
  for (const GuidanceBin& b : g.bins) {
    EXPECT_GT(b.uncertainty.plant_pixels, 20) << b.azimuth_deg << "° / " << b.elevation_deg << "°";
    EXPECT_GE(b.uncertainty.coverage_deg, 0.0);
    // The plant's colour is the same in every pass, the fog's is not: U_ep ≈ 0 means the view
    // integrates the plant only.
    EXPECT_LT(b.uncertainty.mean_u_ep, 1e-6);
    total_cameras += b.training_cameras;
  }
  EXPECT_EQ(total_cameras, 24);
  EXPECT_EQ(g.message.find("inf"), std::string::npos) << g.message;
  EXPECT_EQ(g.message.find("WARNING"), std::string::npos) << g.message;
  // The training band (the middle elevation bin holds the 25° ring) is covered best.
  double band = 0, other = 0;
  for (const GuidanceBin& b : g.bins) {
    (b.elevation_index == 1 ? band : other) += b.uncertainty.coverage_deg / (b.elevation_index == 1 ? 12 : 24);
  }
  EXPECT_LT(band, other);
}

}  // namespace
}  // namespace plantnerf::guidance
