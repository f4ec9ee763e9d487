// Acceptance 3 with a REAL trained field (slow): a scene of coloured spheres (the trainer tests'
// ray-cast scene, a stand-in for a plant) filmed from a ring of cameras with a 90° azimuth gap
// (no camera in [90°, 180°)); a fast-preset field is trained for a short budget; guidance renders
// MC-dropout U_ep and the coverage angle (view_coverage.h, against the training cameras' depth
// maps) from virtual cameras in 12 azimuth bins around the ring's elevation band.
//
// MEASURED (docs/results.md, "Guidance"): with this field MC-dropout U_ep does NOT single out the
// gap — the gap's bins rank last (U_ep ≈ 0.0043 vs ≈ 0.005–0.0066 elsewhere). The coverage angle
// (the default ranking) does: the test asserts that the top-ranked bin lies inside the gap, and
// prints the MC U_ep of every bin beside it.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/guidance/field_view_uncertainty.h"
#include "core/guidance/guidance.h"
#include "core/train/presets.h"
#include "core/train/trainer.h"
#include "core/util/threads.h"
#include "tests/core/train/synthetic_scene.h"
#include "tests/testing.h"

namespace plantnerf::guidance {
namespace {

std::vector<model::ViewInput> RingWithGap(int size) {
  const auto spheres = train::scene::DefaultSpheres();
  std::vector<model::ViewInput> views;
  for (int a = 0; a < 360; a += 15) {
    if (a >= 90 && a < 180) continue;  // the gap
    const double angle = (a + 7.5) * std::numbers::pi / 180.0;
    const Eigen::Vector3d center(3.0 * std::cos(angle), 3.0 * std::sin(angle), (a / 15) % 2 ? 0.9 : 0.3);
    model::ViewInput in;
    in.name = "az" + std::to_string(a);
    in.camera = Camera::Pinhole(size, size, 1.1 * size, 1.1 * size, 0.5 * size, 0.5 * size);
    in.cam_from_world = train::scene::LookAt(center, Eigen::Vector3d::Zero());
    in.image = Image(size, size, 3);
    for (int row = 0; row < size; ++row) {
      for (int col = 0; col < size; ++col) {
        const Ray ray = PixelRay(in.camera, in.cam_from_world, col + 0.5, row + 0.5);
        const Eigen::Vector3d c = train::scene::CastRay(spheres, ray, Eigen::Vector3d::Zero());
        for (int k = 0; k < 3; ++k) in.image.at(col, row, k) = static_cast<float>(c[k]);
      }
    }
    views.push_back(std::move(in));
  }
  return views;
}

TEST(FieldGuidance, TrainedFieldGuidanceRanksTheGapFirst) {
  model::TrainingDataOptions data_options;
  data_options.holdout_every = 0;
  const model::TrainingData data =
      model::TrainingData::FromImages(RingWithGap(48), train::scene::SphereBounds(), data_options);
  Json preset = train::LoadPreset("fast");
  preset["occupancy"]["warmup_updates"] = 2;
  preset["sampling"]["step_size"] = 0.015;
  preset["training"]["occupancy_update_interval"] = 8;
  preset["training"]["mse_warmup_steps"] = 100;
  const Json config = train::ResolveRunConfig(
      preset, {{"iterations", 600}, {"threads", 2}, {"eval_interval", 0}, {"batch_rays", 1024}, {"time_budget_s", 60}}, data);
  train::Trainer trainer(config, &data);
  const train::TrainSummary summary = trainer.Run();
  std::cout << summary.BriefReport() << "\n";
  ASSERT_GT(summary.final_train_psnr, 22.0);

  GuidanceScene scene;
  for (int a = 0; a < 360; a += 15) {
    if (a >= 90 && a < 180) continue;
    const double angle = (a + 7.5) * std::numbers::pi / 180.0;
    scene.training_centers_in_world.emplace_back(3.0 * std::cos(angle), 3.0 * std::sin(angle), (a / 15) % 2 ? 0.9 : 0.3);
  }
  GuidanceOptions options;
  options.azimuth_bins = 12;
  options.elevation_bins = 1;
  options.min_elevation_deg = 0;
  options.max_elevation_deg = 30;
  options.image_size = 24;
  FieldViewOptions view;
  view.mc_passes = 8;
  ThreadPool pool(2);
  trainer.field().SetThreadPool(&pool);
  const std::vector<model::ViewInput> views = RingWithGap(48);
  std::vector<CoverageCamera> cameras;
  for (const auto& v : views) cameras.push_back({v.camera, v.cam_from_world});
  const ViewCoverage coverage(trainer.View(), cameras, CoverageOptions{}, &pool);
  const Guidance g = ComputeGuidance(scene, options, FieldViewUncertainty(trainer.View(), view, &pool, &coverage));
  for (int b : g.ranking) {
    std::cout << "azimuth " << g.bins[b].azimuth_deg << " coverage " << g.bins[b].uncertainty.coverage_deg
              << "° U_ep " << g.bins[b].uncertainty.mean_u_ep
              << " U_al " << g.bins[b].uncertainty.mean_u_al << " cams " << g.bins[b].training_cameras << "\n";
  }
  ASSERT_EQ(g.bins.size(), 12u);
  std::vector<bool> seen(12, false);
  for (int b : g.ranking) seen[b] = true;
  for (bool x : seen) EXPECT_TRUE(x);  // the ranking is a permutation
  double gap_mean = 0, other_mean = 0;
  for (const auto& b : g.bins) {
    const bool in_gap = b.azimuth_deg > 90 && b.azimuth_deg < 180;
    EXPECT_EQ(b.training_cameras == 0, in_gap) << b.azimuth_deg;
    EXPECT_TRUE(std::isfinite(b.uncertainty.mean_u_ep));
    EXPECT_GT(b.uncertainty.mean_u_ep, 0.0);  // dropout passes disagree somewhere in every view
    EXPECT_GT(b.uncertainty.mean_u_al, 0.0);
    (in_gap ? gap_mean : other_mean) += b.uncertainty.mean_u_ep / (in_gap ? 3.0 : 9.0);
  }
  std::cout << "mean U_ep in the gap " << gap_mean << ", elsewhere " << other_mean
            << "; top bin azimuth " << g.bins[g.ranking[0]].azimuth_deg << "\n";
  EXPECT_EQ(g.ranking_score, "coverage_deg");
  const GuidanceBin& top = g.bins[g.ranking[0]];
  EXPECT_GT(top.azimuth_deg, 90.0);
  EXPECT_LT(top.azimuth_deg, 180.0);
  EXPECT_TRUE(top.film_more) << top.advice;
}

}  // namespace
}  // namespace plantnerf::guidance
