// Whole UI frames offscreen through OSMesa: the view region shows each mode's picture, moving α
// changes the interval map's pixels, the infinite-q̂ state is drawn as stripes, and a project
// with missing stages still renders.
#include <gtest/gtest.h>

#include <cstdlib>
#include <set>

#include "render/context.h"
#include "tests/testing.h"
#include "tests/ui/fake_project.h"
#include "ui/app_state.h"
#include "ui/ui_renderer.h"

namespace plantnerf::ui {
namespace {

constexpr int kW = 800, kH = 500;

class UiFrameTest : public ::testing::Test {
 protected:
  void SetUp() override {
    render::ContextOptions o;
    o.backend = render::Backend::kOsMesa;
    context_ = render::CreateContext(o);
    renderer_ = std::make_unique<UiRenderer>(context_.get());
  }
  Rgb8Image Render(AppState& state) {
    Rgb8Image image;
    for (int i = 0; i < 2; ++i) image = renderer_->RenderOffscreen(state, options_, kW, kH);
    return image;
  }
  // Colours of the frame at the centres of a 5×5 grid of view-image pixels, and whether each
  // equals the view picture's own pixel there (the texture is drawn with nearest sampling).
  int MatchingSamples(const AppState& state, const Rgb8Image& frame, std::vector<Rgb8>* samples) {
    const ScreenRect& r = state.view_rect;
    const Rgb8Image& pic = renderer_->view().image;
    int matches = 0;
    for (int j = 0; j < 5; ++j) {
      for (int i = 0; i < 5; ++i) {
        const int ix = (2 * i + 1) * pic.width / 10, iy = (2 * j + 1) * pic.height / 10;
        const float sx = r.min_x + (ix + 0.5f) * (r.max_x - r.min_x) / pic.width;
        const float sy = r.min_y + (iy + 0.5f) * (r.max_y - r.min_y) / pic.height;
        const Rgb8 got = frame.at(static_cast<int>(sx), static_cast<int>(sy));
        const Rgb8 want = pic.at(ix, iy);
        if (samples) samples->push_back(got);
        bool same = true;
        for (int c = 0; c < 3; ++c) same &= std::abs(int(got[c]) - int(want[c])) <= 2;
        matches += same;
      }
    }
    return matches;
  }

  std::unique_ptr<render::Context> context_;
  std::unique_ptr<UiRenderer> renderer_;
  UiOptions options_;
};

TEST_F(UiFrameTest, EachModeDrawsItsPictureAndModesDiffer) {
  plantnerf::testing::TempDir dir;
  ui::testing::WriteFakeProject(dir.path(), 99);
  AppState state;
  ASSERT_TRUE(OpenProject(dir.path(), &state));
  SetAlpha(0.1, &state);
  std::set<std::vector<Rgb8>> distinct;
  for (int i = 0; i < kNumDisplayModes; ++i) {
    state.mode = static_cast<DisplayMode>(i);
    const Rgb8Image frame = Render(state);
    ASSERT_EQ(frame.width, kW);
    ASSERT_FALSE(state.view_rect.empty());
    EXPECT_GT(state.view_rect.min_x, options_.side_panel_width - 1);
    std::vector<Rgb8> samples;
    EXPECT_EQ(MatchingSamples(state, frame, &samples), 25) << DisplayModeName(state.mode);
    distinct.insert(samples);
    if (renderer_->view().has_colorbar) {
      EXPECT_FALSE(renderer_->view().units.empty());
    }
  }
  EXPECT_EQ(distinct.size(), static_cast<size_t>(kNumDisplayModes));
}

TEST_F(UiFrameTest, AlphaChangesTheIntervalMapPixels) {
  plantnerf::testing::TempDir dir;
  ui::testing::WriteFakeProject(dir.path(), 99);
  AppState state;
  ASSERT_TRUE(OpenProject(dir.path(), &state));
  state.mode = DisplayMode::kHalfWidth;
  SetAlpha(0.1, &state);
  std::vector<Rgb8> a, b;
  const Rgb8Image frame_a = Render(state);
  EXPECT_EQ(MatchingSamples(state, frame_a, &a), 25);
  const double max_a = renderer_->view().max_value;
  // The half-width map scales with q̂ (9.0 → 5.0): the colour bar's range follows it, the view
  // shows the new map, and the frame changes.
  SetAlpha(0.5, &state);
  const Rgb8Image frame_b = Render(state);
  EXPECT_EQ(MatchingSamples(state, frame_b, &b), 25);
  EXPECT_NEAR(renderer_->view().max_value / max_a, 5.0 / 9.0, 1e-3);
  EXPECT_NE(frame_a.rgb, frame_b.rgb);
  // The miss mask depends on α through q̂ pixel by pixel.
  state.mode = DisplayMode::kMissMask;
  SetAlpha(0.05, &state);
  std::vector<Rgb8> m1, m2;
  MatchingSamples(state, Render(state), &m1);
  SetAlpha(0.9, &state);
  MatchingSamples(state, Render(state), &m2);
  EXPECT_NE(m1, m2);
}

TEST_F(UiFrameTest, InfiniteQuantileIsDrawnAsStripes) {
  plantnerf::testing::TempDir dir;
  ui::testing::WriteFakeProject(dir.path(), 9);
  AppState state;
  ASSERT_TRUE(OpenProject(dir.path(), &state));
  state.mode = DisplayMode::kHalfWidth;
  SetAlpha(0.05, &state);
  ASSERT_TRUE(state.interval.q_hat_infinite);
  const Rgb8Image frame = Render(state);
  int stripe_a = 0, stripe_b = 0;
  const ScreenRect& r = state.view_rect;
  for (int y = static_cast<int>(r.min_y) + 40; y < static_cast<int>(r.max_y) - 2; y += 3) {
    for (int x = static_cast<int>(r.min_x) + 2; x < static_cast<int>(r.max_x) - 2; x += 3) {
      const Rgb8 c = frame.at(x, y);
      stripe_a += c == kInfiniteStripeA;
      stripe_b += c == kInfiniteStripeB;
    }
  }
  EXPECT_GT(stripe_a, 100);
  EXPECT_GT(stripe_b, 100);
  // A finite α draws a heatmap instead: no stripe colour B.
  SetAlpha(0.3, &state);
  const Rgb8Image finite = Render(state);
  int finite_b = 0;
  for (int y = static_cast<int>(r.min_y) + 40; y < static_cast<int>(r.max_y) - 2; y += 3) {
    for (int x = static_cast<int>(r.min_x) + 2; x < static_cast<int>(r.max_x) - 2; x += 3) {
      finite_b += finite.at(x, y) == kInfiniteStripeB;
    }
  }
  EXPECT_EQ(finite_b, 0);
}

TEST_F(UiFrameTest, ProjectWithMissingStagesRenders) {
  plantnerf::testing::TempDir dir;
  AppState state;
  ASSERT_TRUE(OpenProject(dir.path(), &state));
  for (int i = 0; i < kNumDisplayModes; ++i) {
    state.mode = static_cast<DisplayMode>(i);
    const Rgb8Image frame = Render(state);
    std::set<Rgb8> colours;
    for (int y = 0; y < kH; y += 7) {
      for (int x = 0; x < kW; x += 7) colours.insert(frame.at(x, y));
    }
    EXPECT_GT(colours.size(), 5u);  // panels with text were drawn
  }
  AppState nothing;
  OpenProject(dir / "does-not-exist", &nothing);
  EXPECT_NO_THROW(Render(nothing));
}

TEST_F(UiFrameTest, ScreenshotIsWritten) {
  plantnerf::testing::TempDir dir;
  ui::testing::WriteFakeProject(dir.path(), 99);
  AppState state;
  ASSERT_TRUE(OpenProject(dir.path(), &state));
  state.mode = DisplayMode::kSplitAlEp;
  SaveRgb8Png(dir / "shot.png", Render(state));
  const Image back = LoadImage(dir / "shot.png");
  EXPECT_EQ(back.width, kW);
  EXPECT_EQ(back.height, kH);
}

}  // namespace
}  // namespace plantnerf::ui
