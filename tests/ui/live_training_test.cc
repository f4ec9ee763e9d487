// In-process training for the viewer: iterations advance on the worker thread while UI frames
// (live preview on) are rendered, pause holds the step, stop ends the run, and bad starts are
// reported instead of thrown.
#include "ui/live_training.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <thread>
#include <vector>

#include "core/train/presets.h"
#include "core/train/trainer.h"
#include "render/context.h"
#include "tests/core/train/synthetic_scene.h"
#include "ui/app_state.h"
#include "ui/ui_renderer.h"

namespace plantnerf::ui {
namespace {

using Clock = std::chrono::steady_clock;

std::shared_ptr<const model::TrainingData> Scene() {
  static const auto data =
      std::make_shared<const model::TrainingData>(model::TrainingData::FromImages(
          train::scene::MakeSphereViews(8, 24), train::scene::SphereBounds(), {}));
  return data;
}

Json Config() {
  Json preset = train::LoadPreset("fast");
  preset["occupancy"]["warmup_updates"] = 2;
  preset["sampling"]["step_size"] = 0.02;
  preset["training"]["occupancy_update_interval"] = 8;
  return train::ResolveRunConfig(
      preset,
      Json{{"iterations", 1000000}, {"threads", 1}, {"eval_interval", 0}, {"batch_rays", 256}},
      *Scene());
}

LiveTrainingOptions Options() {
  LiveTrainingOptions o;
  o.log_interval = 2;
  o.nice = 0;
  o.final_image_eval = false;
  return o;
}

int64_t WaitForStep(const LiveTraining& live, int64_t step, double timeout_s) {
  const Clock::time_point t0 = Clock::now();
  while (live.Stats().step < step && live.running() &&
         std::chrono::duration<double>(Clock::now() - t0).count() < timeout_s) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return live.Stats().step;
}

// An offscreen renderer with the live preview in view of a training run (started by Start).
class LivePreviewTest : public ::testing::Test {
 protected:
  LivePreviewTest() : context_(MakeContext()), renderer_(context_.get()) {
    state_.training.live = &live_;
    state_.view_kind = ViewKind::kPreview;
    state_.scene.data.center_in_world = Eigen::Vector3d::Zero();
    state_.scene.data.scale = 1.5;
    state_.scene.orbit.Frame(state_.scene.data);
  }
  static std::unique_ptr<render::Context> MakeContext() {
    render::ContextOptions co;
    co.backend = render::Backend::kOsMesa;
    return render::CreateContext(co);
  }
  // Starts the run and waits for its second step; true when it got there.
  bool Start() {
    std::string error;
    if (!live_.StartWithData(Scene(), Config(), Options(), &error)) {
      ADD_FAILURE() << error;
      return false;
    }
    return WaitForStep(live_, 2, 60.0) > 0;
  }

  std::unique_ptr<render::Context> context_;
  UiRenderer renderer_;
  UiOptions options_;
  AppState state_;
  LiveTraining live_;
};

TEST_F(LivePreviewTest, IterationsAdvanceWhileFramesWithThePreviewAreRendered) {
  ASSERT_TRUE(Start()) << live_.Stats().message;
  LiveTraining& live = live_;
  AppState& state = state_;
  const int64_t first = live.Stats().step;
  int frames = 0;
  const Clock::time_point t0 = Clock::now();
  while (frames < 100000 && (frames < 10 || live.Stats().step < first + 10) &&
         std::chrono::duration<double>(Clock::now() - t0).count() < 60.0) {
    renderer_.RenderOffscreen(state, options_, 480, 320);
    ++frames;
  }
  const LiveTrainingStats st = live.Stats();
  EXPECT_GE(st.step, first + 10) << "training did not advance while " << frames
                                 << " frames were drawn";
  EXPECT_GE(frames, 10);
  EXPECT_GE(state.preview.level, 0) << "the preview never showed a level";
  EXPECT_GT(st.snapshot_version, 1);
  EXPECT_EQ(st.curve_loss.size(), st.curve_step.size());
  EXPECT_FALSE(st.curve_loss.empty());
  live.Stop();
  live.Wait();
  EXPECT_FALSE(live.running());
  EXPECT_TRUE(live.Stats().finished);
}

// The preview's rays are not part of a UI frame: with a 60 ms budget per frame the preview thread
// spends that long per step, while the frame's own preview part (posting the view, taking a
// level) stays at a fraction of it (median over 30 frames). A synchronous preview would put the
// 60 ms into the frame.
TEST_F(LivePreviewTest, PreviewRaysRunOffTheUiThread) {
  state_.preview.options.budget_ms = 60.0;
  ASSERT_TRUE(Start()) << live_.Stats().message;
  LiveTraining& live = live_;
  AppState& state = state_;
  std::vector<double> frame_preview_ms;
  double max_worker_step_ms = 0.0;
  // A full-size frame: the view region is large enough (the preview's final level 480 px wide)
  // that a pass takes many steps, so every step uses its budget.
  for (int frame = 0; frame < 30; ++frame) {
    renderer_.RenderOffscreen(state, options_, 1280, 800);
    frame_preview_ms.push_back(renderer_.last_timings().preview);
    max_worker_step_ms = std::max(max_worker_step_ms, state.preview.ms);
    renderer_.WaitForPreview();
  }
  live.Stop();
  live.Wait();
  EXPECT_GE(state.preview.level, 0) << "the preview never showed a level";
  EXPECT_GT(max_worker_step_ms, 30.0) << "the preview thread never used its budget";
  // The median: a loaded machine may preempt the UI thread in any part of a frame now and then.
  std::nth_element(frame_preview_ms.begin(), frame_preview_ms.begin() + 15, frame_preview_ms.end());
  EXPECT_LT(frame_preview_ms[15], 10.0) << "the frame waited for the preview's rays";
}

TEST(LiveTraining, PauseHoldsTheStepAndResumeContinues) {
  LiveTraining live;
  std::string error;
  ASSERT_TRUE(live.StartWithData(Scene(), Config(), Options(), &error)) << error;
  ASSERT_GT(WaitForStep(live, 4, 60.0), 0);
  EXPECT_FALSE(live.StartWithData(Scene(), Config(), Options(), &error));  // one run at a time
  EXPECT_NE(error.find("still"), std::string::npos) << error;
  live.Pause();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const int64_t held = live.Stats().step;
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  EXPECT_EQ(live.Stats().step, held);
  EXPECT_TRUE(live.Stats().paused);
  live.Resume();
  EXPECT_GT(WaitForStep(live, held + 4, 60.0), held);
  live.Stop();
  live.Wait();
  EXPECT_TRUE(live.Stats().finished);
}

TEST(LiveTraining, BadStartsAreReportedNotThrown) {
  LiveTraining live;
  LiveTrainingOptions bad = Options();
  bad.nice = 40;
  std::string error;
  EXPECT_FALSE(live.Start("/nonexistent", bad, &error));
  EXPECT_NE(error.find("nice"), std::string::npos) << error;
  // A project without poses: the worker fails and says so.
  EXPECT_TRUE(live.Start(std::filesystem::temp_directory_path() / "plantnerf_no_such_project",
                         Options(), &error));
  live.Wait();
  EXPECT_NE(live.Stats().message.find("failed"), std::string::npos) << live.Stats().message;
  EXPECT_FALSE(live.running());
}

}  // namespace
}  // namespace plantnerf::ui
