// Whole-view PSNR / SSIM of a trained tiny scene (core/train/view_metrics.h) with core/eval's
// SSIM, and the trainer's held-out SSIM in its summary.
#include "core/train/view_metrics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/eval/image_metrics.h"
#include "core/train/presets.h"
#include "core/train/trainer.h"
#include "tests/core/train/synthetic_scene.h"

namespace plantnerf::train {
namespace {

double EvalSsim(const float* a, const float* b, int w, int h) {
  const size_t n = static_cast<size_t>(w) * h * 3;
  return eval::Ssim({{a, n}, w, h, 3}, {{b, n}, w, h, 3});
}

const model::TrainingData& Scene() {
  static const model::TrainingData data =
      model::TrainingData::FromImages(scene::MakeSphereViews(8, 32), scene::SphereBounds(), {});
  return data;
}

Json TinyConfig(int iterations) {
  Json preset = LoadPreset("fast");
  preset["occupancy"]["warmup_updates"] = 2;
  preset["sampling"]["step_size"] = 0.015;
  preset["training"]["occupancy_update_interval"] = 8;
  preset["training"]["mse_warmup_steps"] = 100;
  return ResolveRunConfig(preset,
                          Json{{"iterations", iterations}, {"threads", 2}, {"eval_interval", 0},
                               {"batch_rays", 512}},
                          Scene());
}

TEST(ViewMetrics, TrainedSceneHasSsimInUnitRangeAndBetterThanUntrained) {
  Trainer untrained(TinyConfig(10), &Scene());
  ThreadPool pool(2);
  const std::vector<int> views = {0, 1};  // held-out view 0, training view 1
  const auto before = EvaluateViews(untrained.View(), Scene(), views, EvalSsim, &pool);

  Trainer trainer(TinyConfig(200), &Scene());
  trainer.SetSsimFunction(EvalSsim);
  const TrainSummary summary = trainer.Run();
  std::vector<model::RenderResult> renders;
  const auto after = EvaluateViews(trainer.View(), Scene(), views, EvalSsim, &pool, &renders);
  ASSERT_EQ(after.size(), 2u);
  ASSERT_EQ(renders.size(), 2u);
  for (size_t i = 0; i < after.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(after[i].view, views[i]);
    EXPECT_EQ(after[i].heldout, Scene().views()[views[i]].heldout);
    EXPECT_GE(after[i].ssim, 0.0);
    EXPECT_LE(after[i].ssim, 1.0);
    EXPECT_GT(after[i].ssim, before[i].ssim);  // training improves the structure, not only PSNR
    EXPECT_GT(after[i].psnr, before[i].psnr);
    // The PSNR is the one of the render against the view's image.
    model::RayBatch rays;
    Scene().ViewRays(views[i], &rays);
    double sq = 0;
    for (size_t k = 0; k < rays.rgb.size(); ++k) {
      const double d = double(renders[i].rgb[k]) - rays.rgb[k];
      sq += d * d;
    }
    EXPECT_NEAR(after[i].psnr, model::PsnrFromMse(sq / rays.rgb.size()), 1e-9);
    // Identical images: SSIM 1 (the render against itself).
    EXPECT_NEAR(EvalSsim(renders[i].rgb.data(), renders[i].rgb.data(), 32, 32), 1.0, 1e-9);
  }
  EXPECT_GT(after[1].ssim, 0.8) << "training view after 200 steps";
  // The trainer's summary: the held-out views in full, with SSIM.
  ASSERT_EQ(summary.heldout_views.size(), Scene().heldout_views().size());
  EXPECT_NEAR(summary.heldout_ssim, MeanSsim(summary.heldout_views), 1e-12);
  EXPECT_NEAR(summary.heldout_ssim, after[0].ssim, 1e-6);
  EXPECT_NEAR(summary.heldout_image_psnr, after[0].psnr, 1e-6);
  const Json j = summary.ToJson();
  EXPECT_TRUE(j["heldout_ssim"].is_number());
  EXPECT_EQ(j["heldout_views"].size(), summary.heldout_views.size());
  EXPECT_NE(summary.BriefReport().find("SSIM"), std::string::npos);
}

TEST(ViewMetrics, NoSsimFunctionOrTinyViewGivesNaN) {
  Trainer trainer(TinyConfig(5), &Scene());
  ThreadPool pool(2);
  const auto m = EvaluateViews(trainer.View(), Scene(), {0}, nullptr, &pool);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_TRUE(std::isnan(m[0].ssim));
  EXPECT_TRUE(std::isfinite(m[0].psnr));
  const model::TrainingData tiny =
      model::TrainingData::FromImages(scene::MakeSphereViews(3, 8), scene::SphereBounds(), {});
  const auto t = EvaluateViews(trainer.View(), tiny, {0}, EvalSsim, &pool);
  EXPECT_TRUE(std::isnan(t[0].ssim));  // 8×8 is smaller than the 11×11 window
  EXPECT_TRUE(std::isnan(MeanSsim(t)));
  // A run without an SSIM function: image PSNR yes, SSIM NaN; with the option off: neither.
  const TrainSummary s = trainer.Run();
  EXPECT_TRUE(std::isfinite(s.heldout_image_psnr));
  EXPECT_TRUE(std::isnan(s.heldout_ssim));
  Json off = TinyConfig(5);
  off["training"]["heldout_image_eval"] = false;
  Trainer quiet(off, &Scene());
  const TrainSummary q = quiet.Run();
  EXPECT_TRUE(std::isnan(q.heldout_image_psnr));
  EXPECT_TRUE(q.heldout_views.empty());
}

}  // namespace
}  // namespace plantnerf::train
