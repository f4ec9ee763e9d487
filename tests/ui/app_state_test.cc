// AppState logic without a GL context: stages, views, α → q̂ / interval / coverage, infinite q̂.
#include "ui/app_state.h"

#include "core/conformal/metrics.h"
#include "core/conformal/scores.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/testing.h"
#include "tests/ui/fake_project.h"
#include "ui/panels.h"
#include "ui/view_image.h"

namespace plantnerf::ui {
namespace {

TEST(AppState, OpensFakeProjectAndPrefersHeldOutViewWithGroundTruth) {
  plantnerf::testing::TempDir dir;
  ui::testing::WriteFakeProject(dir.path(), 99);
  AppState state;
  ASSERT_TRUE(OpenProject(dir.path(), &state));
  EXPECT_TRUE(state.project.stages.maps);
  EXPECT_TRUE(state.project.stages.calibration);
  EXPECT_FALSE(state.project.stages.model);
  EXPECT_FALSE(state.project.stages.mesh);
  ASSERT_EQ(state.maps.views.size(), 2u);
  EXPECT_EQ(state.maps.current_view, 1);
  EXPECT_TRUE(state.maps.views[1].heldout);
  EXPECT_TRUE(state.maps.views[1].has_gt);
  EXPECT_EQ(state.maps.view.width, ui::testing::kFakeWidth);
  EXPECT_EQ(state.interval.quantile.n(), 99);
  EXPECT_GE(state.interval.coverage, 0.0);
}

TEST(AppState, HeldOutGroundTruthComesFromTheDatasetImage) {
  plantnerf::testing::TempDir dir;
  ui::testing::WriteFakeProject(dir.path(), 99, /*gt_in_maps=*/false);
  AppState state;
  ASSERT_TRUE(OpenProject(dir.path(), &state));
  EXPECT_TRUE(state.project.stages.poses);  // transforms.json in the project folder
  ASSERT_EQ(state.maps.current_view, 1);
  EXPECT_TRUE(state.maps.views[1].has_gt);
  EXPECT_FALSE(state.maps.views[0].has_gt);  // a training view: no error / miss modes
  ASSERT_EQ(state.maps.view.gt.size(), state.maps.view.rgb.size());
  // 8-bit PNG: within half a level of the float ground truth.
  const float want = state.maps.view.rgb[0] + 0.05f * std::sin(0.0f);
  EXPECT_NEAR(state.maps.view.gt[0], want, 1.0f / 255.0f);
  EXPECT_GE(state.interval.coverage, 0.0);
}

TEST(AppState, AlphaMovesQuantileIntervalAndCoverage) {
  plantnerf::testing::TempDir dir;
  ui::testing::WriteFakeProject(dir.path(), 99);
  AppState state;
  ASSERT_TRUE(OpenProject(dir.path(), &state));
  SetAlpha(0.1, &state);
  ASSERT_FALSE(state.interval.q_hat_infinite);
  // n = 99, α = 0.1: k = ⌈100·0.9⌉ = 90 → score 9.0.
  EXPECT_NEAR(state.interval.q_hat, 9.0, 1e-5);
  const std::vector<float> hw_01 = state.interval.half_width;
  const double cov_01 = state.interval.coverage;
  SetAlpha(0.5, &state);
  EXPECT_NEAR(state.interval.q_hat, 5.0, 1e-5);
  ASSERT_EQ(hw_01.size(), state.interval.half_width.size());
  EXPECT_GT(hw_01[10], state.interval.half_width[10]);
  EXPECT_GE(cov_01, state.interval.coverage);
}

// An α change reuses the view's cached scores (they do not depend on α) and gives the coverage a
// fresh computation gives; a new U source or new maps rebuild the cache.
TEST(AppState, AlphaReusesCachedScoresAndMatchesAFreshComputation) {
  plantnerf::testing::TempDir dir;
  ui::testing::WriteFakeProject(dir.path(), 99);
  AppState state;
  ASSERT_TRUE(OpenProject(dir.path(), &state));
  SetAlpha(0.1, &state);
  ASSERT_TRUE(state.interval.score_cache.curve.has_value());
  const float* scores_before = state.interval.view_scores.data();
  for (double alpha : {0.05, 0.2, 0.5, 0.9}) {
    SetAlpha(alpha, &state);
    EXPECT_EQ(state.interval.view_scores.data(), scores_before) << "scores recomputed on an α change";
    const std::vector<float> fresh = conformal::ComputeScores(
        state.maps.view.rgb, state.maps.view.gt, IntervalUncertainty(state), state.interval.epsilon, "test");
    const conformal::CoverageCurve curve(fresh);
    EXPECT_EQ(state.interval.coverage, curve.At(state.interval.q_hat)) << alpha;
  }
  state.interval.source = conformal::UncertaintySource::kAleatoric;
  SetAlpha(0.1, &state);
  EXPECT_EQ(state.interval.score_cache.source, static_cast<int>(conformal::UncertaintySource::kAleatoric));
  const std::vector<float> fresh = conformal::ComputeScores(state.maps.view.rgb, state.maps.view.gt,
                                                            state.maps.view.u_al, state.interval.epsilon, "test");
  EXPECT_EQ(state.interval.view_scores, fresh);
  const uint64_t revision = state.interval.score_cache.maps_revision;
  ASSERT_TRUE(SelectView(state.maps.current_view, &state));
  EXPECT_GT(state.interval.score_cache.maps_revision, revision);
}

TEST(AppState, TooFewScoresGivesInfiniteQuantileWithMessage) {
  plantnerf::testing::TempDir dir;
  ui::testing::WriteFakeProject(dir.path(), 9);
  AppState state;
  ASSERT_TRUE(OpenProject(dir.path(), &state));
  SetAlpha(0.05, &state);  // needs α ≥ 1/10
  EXPECT_TRUE(state.interval.q_hat_infinite);
  EXPECT_NE(state.interval.q_hat_text.find("too few calibration scores"), std::string::npos);
  EXPECT_TRUE(std::isinf(state.interval.half_width[0]));
  EXPECT_EQ(state.interval.coverage, 1.0);
  state.mode = DisplayMode::kHalfWidth;
  const ViewImage view = ComposeViewImage(state);
  EXPECT_FALSE(view.has_colorbar);
  EXPECT_FALSE(view.notice.empty());
  SetAlpha(0.2, &state);
  EXPECT_FALSE(state.interval.q_hat_infinite);
}

TEST(AppState, MissingProjectAndStagesAreListedNotFatal) {
  plantnerf::testing::TempDir dir;
  AppState state;
  EXPECT_FALSE(OpenProject(dir / "nope", &state));
  EXPECT_FALSE(state.project.missing.empty());
  ASSERT_TRUE(OpenProject(dir.path(), &state));  // empty folder: every stage missing
  EXPECT_EQ(state.project.missing.size(), 6u);
  EXPECT_TRUE(state.maps.views.empty());
  EXPECT_TRUE(state.interval.q_hat_infinite);
  for (int i = 0; i < kNumDisplayModes; ++i) {
    state.mode = static_cast<DisplayMode>(i);
    const ViewImage view = ComposeViewImage(state);
    EXPECT_FALSE(view.notice.empty()) << DisplayModeName(state.mode);
  }
}

TEST(AppState, CorruptMapIsAStatusNotACrash) {
  plantnerf::testing::TempDir dir;
  ui::testing::WriteFakeProject(dir.path(), 0);
  WriteFileAtomic(dir / "maps/000_a_u_al.tiff", "not a tiff");
  AppState state;
  ASSERT_TRUE(OpenProject(dir.path(), &state));
  EXPECT_FALSE(SelectView(0, &state));
  EXPECT_FALSE(state.status.empty());
}

TEST(ViewImage, SplitViewIsUAlBesideUEp) {
  plantnerf::testing::TempDir dir;
  ui::testing::WriteFakeProject(dir.path(), 0);
  AppState state;
  ASSERT_TRUE(OpenProject(dir.path(), &state));
  state.mode = DisplayMode::kUAl;
  const ViewImage al = ComposeViewImage(state);
  state.mode = DisplayMode::kUEp;
  const ViewImage ep = ComposeViewImage(state);
  state.mode = DisplayMode::kSplitAlEp;
  const ViewImage split = ComposeViewImage(state);
  const int w = state.maps.view.width;
  ASSERT_EQ(split.image.width, 2 * w + 4);
  ASSERT_TRUE(split.has_second_range);
  for (int y = 0; y < state.maps.view.height; y += 5) {
    for (int x = 0; x < w; x += 5) {
      EXPECT_EQ(split.image.at(x, y), al.image.at(x, y));
      EXPECT_EQ(split.image.at(w + 4 + x, y), ep.image.at(x, y));
    }
  }
  EXPECT_NE(al.image.rgb, ep.image.rgb);
}

TEST(AppState, DisplayModeNamesRoundTrip) {
  for (int i = 0; i < kNumDisplayModes; ++i) {
    const auto mode = static_cast<DisplayMode>(i);
    EXPECT_EQ(DisplayModeFromName(DisplayModeName(mode)), mode);
  }
  EXPECT_FALSE(DisplayModeFromName("nonsense"));
}

TEST(UiOptions, DefaultsAreValid) {
  std::string error;
  EXPECT_TRUE(UiOptions().IsValid(&error)) << error;
  UiOptions bad;
  bad.side_panel_width = 10;
  EXPECT_FALSE(bad.IsValid(&error));
}

TEST(LogBuffer, KeepsTheLastLines) {
  LogBuffer log(3);
  for (int i = 0; i < 5; ++i) log.Add(LogLevel::kInfo, fmt::format("line {}", i));
  const auto lines = log.Lines();
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines.back(), "[info] line 4");
}

}  // namespace
}  // namespace plantnerf::ui
