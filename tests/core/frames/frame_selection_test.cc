// Pure selection logic on hand-made score tables: normalisation, the hard rules, NMS, top-N,
// uniform spacing and the documented outcomes of degenerate inputs.
#include "core/frames/frame_selection.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/util/check.h"
#include "core/util/rng.h"
#include "tests/testing.h"

namespace plantnerf::frames {
namespace {

// A steadily moving, uniformly sharp video of `t` frames with small seeded variations.
std::vector<RawFrameScores> MovingVideo(int t, uint64_t seed = testing::kTestSeed) {
  Rng rng(seed);
  std::vector<RawFrameScores> scores(t);
  for (int i = 0; i < t; ++i) {
    auto& s = scores[i];
    s.index = i;
    s.sharpness = 100.0 + 10.0 * rng.UniformDouble();
    s.has_previous = i > 0;
    s.motion = i > 0 ? 0.01 + 0.005 * rng.UniformDouble() : 0.0;
    s.motion_p90 = i > 0 ? 2.0 * s.motion : 0.0;
    s.coverage = i > 0 ? 0.05 + 0.02 * rng.UniformDouble() : 0.0;
  }
  return scores;
}

std::vector<int64_t> KeptWithVerdict(const SelectionResult& r, FrameVerdict v) {
  std::vector<int64_t> out;
  for (const auto& d : r.decisions) {
    if (d.verdict == v) out.push_back(d.raw.index);
  }
  return out;
}

TEST(FrameSelectionOptions, DefaultsAreValid) {
  FrameSelectionOptions options;
  std::string error;
  EXPECT_TRUE(options.IsValid(&error)) << error;
  EXPECT_DOUBLE_EQ(options.weights[0], 0.4);
  EXPECT_DOUBLE_EQ(options.weights[1], 0.3);
  EXPECT_DOUBLE_EQ(options.weights[2], 0.3);
  EXPECT_EQ(options.nms_window, 5);
}

TEST(FrameSelectionOptions, RejectsEachBadValueWithItsName) {
  struct Case {
    std::function<void(FrameSelectionOptions*)> change;
    std::string name;
  };
  const std::vector<Case> cases = {
      {[](auto* o) { o->num_frames = 2; }, "num_frames"},
      {[](auto* o) {
         o->weights = {-0.1, 0.5, 0.6};
       },
       "weights"},
      {[](auto* o) {
         o->weights = {0, 0, 0};
       },
       "weights"},
      {[](auto* o) {
         o->weights = {NAN, 0.5, 0.5};
       },
       "weights"},
      {[](auto* o) { o->nms_window = 0; }, "nms_window"},
      {[](auto* o) { o->flow_max_side = 8; }, "flow_max_side"},
      {[](auto* o) { o->sharpness_max_side = 10; }, "sharpness_max_side"},
      {[](auto* o) { o->coverage_span = 0; }, "coverage_span"},
      {[](auto* o) { o->duplicate_max_motion = -1; }, "duplicate_max_motion"},
      {[](auto* o) { o->duplicate_relative_motion = 1.5; }, "duplicate_relative_motion"},
      {[](auto* o) { o->blur_ratio = 1.0; }, "blur_ratio"},
      {[](auto* o) { o->blur_window = 0; }, "blur_window"},
      {[](auto* o) { o->num_threads = -2; }, "num_threads"},
      {[](auto* o) { o->batch_size = 1; }, "batch_size"},
      {[](auto* o) { o->image_format = "gif"; }, "image_format"},
  };
  for (const auto& c : cases) {
    FrameSelectionOptions options;
    c.change(&options);
    std::string error;
    EXPECT_FALSE(options.IsValid(&error)) << c.name;
    EXPECT_NE(error.find(c.name), std::string::npos) << error;
  }
}

TEST(FrameSelectionOptions, ParsesNames) {
  EXPECT_EQ(ParseStrategy("uniform", "--strategy"), SelectionStrategy::kUniform);
  EXPECT_EQ(ParseStrategy("visar", "--strategy"), SelectionStrategy::kVisar);
  EXPECT_THROW(ParseStrategy("best", "--strategy"), UserError);
  EXPECT_EQ(ParseNormalization("rank", "x"), ScoreNormalization::kRank);
  EXPECT_THROW(ParseNormalization("zscore", "x"), UserError);
  const Json j = FrameSelectionOptions{}.ToJson();
  EXPECT_EQ(j.at("strategy"), "visar");
  EXPECT_EQ(j.at("nms_window"), 5);
}

TEST(NormalizeScores, RobustMinMaxAndRank) {
  std::vector<double> values;
  for (int i = 0; i <= 100; ++i) values.push_back(i);
  values.push_back(1e6);  // an outlier does not squash the others
  const auto n = NormalizeScores(values, ScoreNormalization::kRobustMinMax);
  EXPECT_DOUBLE_EQ(n.front(), 0.0);
  EXPECT_DOUBLE_EQ(n.back(), 1.0);
  EXPECT_NEAR(n[50], 0.5, 0.06);
  const auto r = NormalizeScores({3.0, 1.0, 2.0, 2.0}, ScoreNormalization::kRank);
  EXPECT_DOUBLE_EQ(r[0], 1.0);
  EXPECT_DOUBLE_EQ(r[1], 0.0);
  EXPECT_DOUBLE_EQ(r[2], 0.5);  // ties share the mean rank (1.5 / 3)
  EXPECT_DOUBLE_EQ(r[3], 0.5);
  const auto c = NormalizeScores({4.0, 4.0, 4.0}, ScoreNormalization::kRobustMinMax);
  for (double v : c) EXPECT_EQ(v, 0.0);
}

TEST(ComposeCoverage, MultipliesConsecutiveHomographies) {
  std::vector<RawFrameScores> scores(4);
  for (int i = 1; i < 4; ++i) {
    scores[i].has_previous = true;
    scores[i].homography_from_previous = {1, 0, 0.1, 0, 1, 0, 0, 0, 1};  // shift x by 0.1
  }
  ComposeCoverage(2, &scores);
  EXPECT_NEAR(scores[0].coverage, 0.0, 1e-12);
  EXPECT_NEAR(scores[1].coverage, 0.1, 1e-12);
  EXPECT_NEAR(scores[2].coverage, 0.2, 1e-12);
  EXPECT_NEAR(scores[3].coverage, 0.2, 1e-12);  // span 2: only the last two steps
  ComposeCoverage(1, &scores);
  EXPECT_NEAR(scores[3].coverage, 0.1, 1e-12);
}

TEST(SelectFromScores, KeepsNFramesAtLeastOmegaApart) {
  FrameSelectionOptions options;
  options.num_frames = 15;
  options.max_gap = 1000;  // the spacing rule off: NMS + top-N alone
  const auto scores = MovingVideo(200);
  const auto result = SelectFromScores(scores, options);
  ASSERT_EQ(result.kept.size(), 15u);
  EXPECT_FALSE(result.nms_relaxed);
  for (size_t k = 1; k < result.kept.size(); ++k) {
    EXPECT_GE(result.kept[k] - result.kept[k - 1], options.nms_window);
  }
  // Every frame has a verdict; NMS-suppressed frames lie within ω of a kept one.
  for (const auto& d : result.decisions) {
    if (d.verdict != FrameVerdict::kNms) continue;
    bool near = false;
    for (int64_t k : result.kept) near = near || std::abs(k - d.raw.index) < options.nms_window;
    EXPECT_TRUE(near) << d.raw.index;
  }
  // The kept frames are the best-scoring ones NMS allows: no "rank" frame beats the worst kept.
  double worst_kept = 1e9;
  for (int64_t k : result.kept) worst_kept = std::min(worst_kept, result.decisions[k].score);
  for (const auto& d : result.decisions) {
    if (d.verdict == FrameVerdict::kRank) EXPECT_LE(d.score, worst_kept);
  }
}

TEST(SelectFromScores, ScoreIsTheWeightedSumOfNormalisedScores) {
  FrameSelectionOptions options;
  options.num_frames = 5;
  options.weights = {0.2, 0.5, 0.3};
  const auto result = SelectFromScores(MovingVideo(40), options);
  for (const auto& d : result.decisions) {
    EXPECT_NEAR(d.score, 0.2 * d.sharpness + 0.5 * d.motion + 0.3 * d.coverage, 1e-12);
    EXPECT_GE(d.sharpness, 0.0);
    EXPECT_LE(d.sharpness, 1.0);
  }
}

TEST(SelectFromScores, DropsDuplicatesAndBlurredFramesEvenWithHighOtherScores) {
  auto scores = MovingVideo(120);
  // Duplicates: no motion at all (a paused camera), but perfectly sharp.
  for (int i : {30, 31, 32, 77}) {
    scores[i].motion = 0.0;
    scores[i].motion_p90 = 0.0;
    scores[i].sharpness = 1000.0;
  }
  // Blurred: a quarter of the local sharpness, but large motion and coverage.
  for (int i : {10, 50, 51, 90}) {
    scores[i].sharpness = 25.0;
    scores[i].motion = 0.2;
    scores[i].motion_p90 = 0.4;
    scores[i].coverage = 1.0;
  }
  FrameSelectionOptions options;
  options.num_frames = 15;
  const auto result = SelectFromScores(scores, options);
  EXPECT_EQ(KeptWithVerdict(result, FrameVerdict::kDuplicate),
            (std::vector<int64_t>{30, 31, 32, 77}));
  EXPECT_EQ(KeptWithVerdict(result, FrameVerdict::kBlurred),
            (std::vector<int64_t>{10, 50, 51, 90}));
  EXPECT_EQ(result.num_duplicates, 4);
  EXPECT_EQ(result.num_blurred, 4);
  ASSERT_EQ(result.kept.size(), 15u);
}

TEST(SelectFromScores, FirstFrameIsNeverADuplicate) {
  auto scores = MovingVideo(30);
  FrameSelectionOptions options;
  options.num_frames = 3;
  const auto result = SelectFromScores(scores, options);
  EXPECT_NE(result.decisions[0].verdict, FrameVerdict::kDuplicate);
}

TEST(SelectFromScores, NGreaterThanFrameCountIsAUserError) {
  FrameSelectionOptions options;
  options.num_frames = 15;
  try {
    SelectFromScores(MovingVideo(10), options);
    FAIL() << "expected UserError";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("at most 10"), std::string::npos) << e.what();
  }
}

TEST(SelectFromScores, AllIdenticalFramesIsAUserError) {
  auto scores = MovingVideo(50);
  for (auto& s : scores) {
    s.motion = 0.0;
    s.motion_p90 = 0.0;
    s.coverage = 0.0;
    s.sharpness = 100.0;
  }
  FrameSelectionOptions options;
  options.num_frames = 15;
  try {
    SelectFromScores(scores, options);
    FAIL() << "expected UserError";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("only 1 usable frame"), std::string::npos) << e.what();
  }
}

TEST(SelectFromScores, RelaxesNmsOrKeepsFewerWhenShort) {
  // 20 frames, N = 8, ω = 5: at most 4 frames fit 5 apart, so NMS must be relaxed.
  FrameSelectionOptions options;
  options.num_frames = 8;
  options.max_gap = 1000;  // the spacing rule off: NMS + top-N alone
  const auto relaxed = SelectFromScores(MovingVideo(20), options);
  EXPECT_EQ(relaxed.kept.size(), 8u);
  EXPECT_TRUE(relaxed.nms_relaxed);
  int relaxed_count = 0;
  for (const auto& d : relaxed.decisions) relaxed_count += d.kept_by_relaxed_nms ? 1 : 0;
  EXPECT_GE(relaxed_count, 4);
  options.relax_nms_when_short = false;
  const auto strict = SelectFromScores(MovingVideo(20), options);
  EXPECT_LT(strict.kept.size(), 8u);
  EXPECT_GE(strict.kept.size(), 3u);
  EXPECT_FALSE(strict.message.empty());
  for (size_t k = 1; k < strict.kept.size(); ++k) {
    EXPECT_GE(strict.kept[k] - strict.kept[k - 1], 5);
  }
}

// Scores that favour one stretch of the video: NMS + top-N keeps clusters there and leaves gaps.
std::vector<RawFrameScores> ClusteredVideo(int t) {
  std::vector<RawFrameScores> scores = MovingVideo(t);
  for (int i = 0; i < t; ++i) {
    scores[i].sharpness = (i % 20 < 6) ? 200.0 + i : 100.0 + 0.01 * i;  // sharp stretches
  }
  return scores;
}

int WidestGap(const SelectionResult& result, int t) {
  int widest = static_cast<int>(result.kept.front()) + 1;  // from the start
  for (size_t k = 1; k < result.kept.size(); ++k) {
    widest = std::max<int>(widest, static_cast<int>(result.kept[k] - result.kept[k - 1]));
  }
  return std::max<int>(widest, t - static_cast<int>(result.kept.back()));  // to the end
}

TEST(SelectFromScores, SpacingRuleClosesGapsAndKeepsN) {
  // 60 frames, N = 30 (a real 60-frame orbit): automatic G = ceil(1.5 · 60 / 30) = 3.
  const int t = 60;
  FrameSelectionOptions options;
  options.num_frames = 30;
  options.max_gap = 1000;
  const auto nms_only = SelectFromScores(ClusteredVideo(t), options);
  ASSERT_EQ(nms_only.kept.size(), 30u);
  EXPECT_GT(WidestGap(nms_only, t), 3);  // the failure the rule is for
  options.max_gap = 0;
  const auto spaced = SelectFromScores(ClusteredVideo(t), options);
  EXPECT_EQ(spaced.max_gap, 3);
  ASSERT_EQ(spaced.kept.size(), 30u);
  EXPECT_LE(WidestGap(spaced, t), 3);
  EXPECT_LE(spaced.widest_gap, 3);
  EXPECT_GT(spaced.spacing_added, 0);
  int flagged = 0, dropped = 0;
  for (const auto& d : spaced.decisions) {
    flagged += d.kept_for_spacing ? 1 : 0;
    dropped += d.verdict == FrameVerdict::kSpacing ? 1 : 0;
    if (d.kept_for_spacing) EXPECT_EQ(d.verdict, FrameVerdict::kKept);
  }
  EXPECT_EQ(flagged, spaced.spacing_added);
  EXPECT_GT(dropped, 0);
  EXPECT_EQ(VerdictName(FrameVerdict::kSpacing), "spacing");
}

TEST(SelectFromScores, SpacingRuleNeverKeepsBlurredOrDuplicateFrames) {
  // Frames 10…29 are blurred: the gap across them cannot be closed, and is left as it is.
  const int t = 60;
  std::vector<RawFrameScores> scores = MovingVideo(t);
  for (int i = 10; i < 30; ++i) scores[i].sharpness = 1.0;
  FrameSelectionOptions options;
  options.num_frames = 20;
  options.blur_window = 30;
  const auto result = SelectFromScores(scores, options);
  for (int64_t k : result.kept) EXPECT_TRUE(k < 10 || k >= 30) << k;
  EXPECT_EQ(result.kept.size(), 20u);
  for (size_t k = 1; k < result.kept.size(); ++k) {
    if (result.kept[k - 1] < 10 && result.kept[k] >= 30) continue;  // the blurred stretch
    EXPECT_LE(result.kept[k] - result.kept[k - 1], result.max_gap);
  }
}

TEST(SelectFromScores, UniformIsEvenlySpacedWithEnds) {
  FrameSelectionOptions options;
  options.strategy = SelectionStrategy::kUniform;
  options.num_frames = 5;
  const auto result = SelectFromScores(MovingVideo(101), options);
  EXPECT_EQ(result.kept, (std::vector<int64_t>{0, 25, 50, 75, 100}));
  options.num_frames = 10;
  const auto all = SelectFromScores(MovingVideo(10), options);
  EXPECT_EQ(all.kept.size(), 10u);
  for (const auto& d : result.decisions) {
    EXPECT_TRUE(d.verdict == FrameVerdict::kKept || d.verdict == FrameVerdict::kUniform);
  }
}

TEST(SelectFromScores, IsDeterministic) {
  FrameSelectionOptions options;
  options.num_frames = 12;
  const auto a = SelectFromScores(MovingVideo(150), options);
  const auto b = SelectFromScores(MovingVideo(150), options);
  EXPECT_EQ(a.kept, b.kept);
  for (size_t i = 0; i < a.decisions.size(); ++i) {
    EXPECT_EQ(a.decisions[i].score, b.decisions[i].score);
  }
}

}  // namespace
}  // namespace plantnerf::frames
