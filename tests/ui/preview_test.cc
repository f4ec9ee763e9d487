// The progressive preview: levels refine 1/8 → 1/1 while the camera rests, a Step stays near its
// time budget, a snapshot published mid-pass waits until the pass is complete, and a camera move
// restarts at the coarsest level.
#include "ui/preview.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <vector>

#include "core/geometry/rigid3.h"
#include "core/train/presets.h"
#include "core/train/trainer.h"
#include "tests/core/train/synthetic_scene.h"
#include "ui/preview_worker.h"

namespace plantnerf::ui {
namespace {

struct Model {
  model::TrainingData data = model::TrainingData::FromImages(train::scene::MakeSphereViews(4, 16),
                                                             train::scene::SphereBounds(), {});
  train::Trainer trainer{train::ResolveRunConfig(train::LoadPreset("fast"),
                                                 Json{{"threads", 1}, {"iterations", 10}}, data),
                         &data};

  // A snapshot that renders with the trainer's (untouched) model.
  std::shared_ptr<const ModelSnapshot> Snapshot(int64_t version) {
    auto s = std::make_shared<ModelSnapshot>();
    s->view = trainer.View();
    s->version = version;
    s->step = version;
    return s;
  }
};

TEST(ProgressivePreview, RefinesWithinItsBudgetAndFinishesAPassBeforeANewSnapshot) {
  Model model;
  const Camera camera = Camera::Pinhole(128, 96, 120, 120, 64, 48);
  const Rigid3 pose = train::scene::LookAt(Eigen::Vector3d(3, 0, 0.5), Eigen::Vector3d::Zero());
  PreviewOptions o;
  o.budget_ms = 8.0;
  o.max_width = 128;
  std::string error;
  ASSERT_TRUE(o.IsValid(&error)) << error;
  ProgressivePreview preview;
  auto first = model.Snapshot(1);
  int steps = 0;
  std::vector<double> step_ms;
  int last_level = -1;
  int first_snapshot_finest = -1;  // finest level shown with snapshot 1
  bool published_second = false;
  while (!(preview.complete() && preview.image_step() == 2) && steps < 20000) {
    // The second snapshot arrives while level 2 (1/2) is being rendered.
    auto snap = first;
    if (preview.shown_level() >= 1 || published_second) {
      published_second = true;
      snap = model.Snapshot(2);
    }
    preview.Step(camera, pose, snap, o);
    step_ms.push_back(preview.last_ms());
    if (preview.image_step() == 1) first_snapshot_finest = preview.shown_level();
    // Levels only get finer within a pass (several may complete in one step).
    if (preview.image_step() == 1) {
      EXPECT_GE(preview.shown_level(), last_level);
    }
    last_level = preview.shown_level();
    ++steps;
  }
  ASSERT_TRUE(preview.complete());
  EXPECT_EQ(preview.image_step(), 2);
  EXPECT_EQ(preview.shown_level(), o.levels - 1);
  EXPECT_EQ(preview.image().width, 128);
  EXPECT_EQ(preview.image().height, 96);
  EXPECT_EQ(first_snapshot_finest, o.levels - 1)
      << "the pass of snapshot 1 was restarted by snapshot 2 before it was complete";
  // Steps stay near their budget: the last chunk may overrun it a little, and the budget is wall
  // time, which a loaded machine stretches (the 90th percentile, with room for preemption).
  std::sort(step_ms.begin(), step_ms.end());
  const double p90 = step_ms[step_ms.size() * 9 / 10];
  EXPECT_LT(p90, 2.5 * o.budget_ms) << "90th percentile step " << p90 << " ms of " << steps;

  // A camera move restarts at the coarsest level: the first picture after it is a coarse one.
  const Rigid3 moved = train::scene::LookAt(Eigen::Vector3d(0, 3, 0.5), Eigen::Vector3d::Zero());
  preview.Step(camera, moved, model.Snapshot(2), o);
  EXPECT_FALSE(preview.complete());
  while (!preview.Step(camera, moved, model.Snapshot(2), o) && steps < 40000) ++steps;
  EXPECT_LT(preview.shown_level(), o.levels - 1);
}

// A Step whose budget covers several levels renders each of them whole, with the rays of its own
// size: the final picture equals the one that small steps build level by level (a level started
// inside a Step once kept the previous level's pixel count and ray spacing, so the last level
// was a strip of wrongly placed rows above black).
TEST(ProgressivePreview, LevelsFinishedInOneStepAreWholeAndEqualSmallSteps) {
  Model model;
  const Camera camera = Camera::Pinhole(96, 64, 90, 90, 48, 32);
  const Rigid3 pose = train::scene::LookAt(Eigen::Vector3d(3, 0, 0.5), Eigen::Vector3d::Zero());
  auto snap = model.Snapshot(1);
  PreviewOptions small;
  small.max_width = 96;
  small.budget_ms = 1.0;
  ProgressivePreview stepwise;
  for (int i = 0; i < 100000 && !stepwise.complete(); ++i) stepwise.Step(camera, pose, snap, small);
  ASSERT_TRUE(stepwise.complete());
  PreviewOptions big = small;
  big.budget_ms = 1e6;  // the whole pass in one call
  ProgressivePreview at_once;
  at_once.Step(camera, pose, snap, big);
  ASSERT_TRUE(at_once.complete());
  ASSERT_EQ(at_once.image().width, 96);
  ASSERT_EQ(at_once.image().height, 64);
  ASSERT_EQ(at_once.image().rgb.size(), stepwise.image().rgb.size());
  int differing = 0;
  for (size_t i = 0; i < at_once.image().rgb.size(); ++i) {
    differing += std::abs(at_once.image().rgb[i] - stepwise.image().rgb[i]) > 1;
  }
  EXPECT_EQ(differing, 0) << "of " << at_once.image().rgb.size() << " channel values";
  // The untrained field renders a grey picture: no pixel of the last rows is left black.
  const Rgb8Image& img = at_once.image();
  int black = 0;
  for (int x = 0; x < img.width; ++x) {
    const size_t p = 3 * (static_cast<size_t>(img.height - 1) * img.width + x);
    black += img.rgb[p] == 0 && img.rgb[p + 1] == 0 && img.rgb[p + 2] == 0;
  }
  EXPECT_EQ(black, 0) << "the bottom row of the last level was never rendered";
}

// The worker renders on its own thread: Request returns at once however long a step takes, levels
// are taken as they finish (coarse to fine, each once), and grants made while a step runs do not
// pile up into a backlog of steps.
TEST(PreviewWorker, RendersOffTheCallingThreadAndGrantsDoNotPileUp) {
  using Clock = std::chrono::steady_clock;
  Model model;
  const Camera camera = Camera::Pinhole(128, 96, 120, 120, 64, 48);
  const Rigid3 pose = train::scene::LookAt(Eigen::Vector3d(3, 0, 0.5), Eigen::Vector3d::Zero());
  PreviewOptions o;
  o.budget_ms = 40.0;
  o.max_width = 128;
  auto snap = model.Snapshot(1);
  PreviewWorker worker;
  Rgb8Image image;
  PreviewStatus status;
  EXPECT_FALSE(worker.Take(&image, &status));
  EXPECT_EQ(status.shown_level, -1);

  // 50 grants in a row while the first step (40 ms) runs: at most a few steps follow, not 50.
  const Clock::time_point t0 = Clock::now();
  for (int i = 0; i < 50; ++i) worker.Request(camera, pose, snap, o);
  const double request_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  worker.WaitIdle();
  worker.Take(&image, &status);
  EXPECT_LT(request_ms, 20.0) << "Request waited for the rays";
  EXPECT_GE(status.steps, 1);
  EXPECT_LE(status.steps, 5) << "grants piled up";
  EXPECT_GT(status.last_ms, 0.0);

  // One grant per frame until the pass is complete: every level is taken once, coarse to fine.
  std::vector<int> taken_levels;
  if (status.shown_level >= 0) taken_levels.push_back(status.shown_level);
  for (int frame = 0; frame < 2000 && !status.complete; ++frame) {
    worker.Request(camera, pose, snap, o);
    worker.WaitIdle();
    if (worker.Take(&image, &status)) taken_levels.push_back(status.shown_level);
  }
  ASSERT_TRUE(status.complete);
  EXPECT_EQ(status.image_step, 1);
  EXPECT_EQ(image.width, 128);
  EXPECT_EQ(image.height, 96);
  ASSERT_FALSE(taken_levels.empty());
  EXPECT_EQ(taken_levels.back(), o.levels - 1);
  EXPECT_TRUE(std::is_sorted(taken_levels.begin(), taken_levels.end()));
  EXPECT_FALSE(worker.Take(&image, &status)) << "the same level was taken twice";
}

}  // namespace
}  // namespace plantnerf::ui
