// VISAR frame selection (paper §3.3): from three raw per-frame scores to the N
// frames that are kept, with the reason every other frame was dropped.
//
//   s = α1·ψ_sharp + α2·ψ_motion + α3·ψ_coverage   (defaults 0.4 / 0.3 / 0.3)
//
// Each ψ is the raw score normalised over the whole video (robust min-max between the 5th and
// 95th percentile, or rank), so the weights mean what they say. Two hard rules come first,
// because a weighted sum alone can still pick a bad frame:
//  - "duplicate": motion since the previous frame is (near) zero. The camera did not move, so the
//    frame adds nothing a neighbour does not have. The first frame of a static run is kept as a
//    candidate; its copies are dropped.
//  - "blurred": sharpness is far below the local median (ratio `blur_ratio` in a window of
//    ±`blur_window` frames): motion blur or focus hunting.
// Then temporal non-maximum suppression: frames are visited by decreasing score and a frame is
// kept only if no kept frame lies fewer than ω frames away ("nms"); once N frames are kept the
// rest are dropped ("rank"). Last, a spacing rule (not in the paper): no two neighbouring kept
// frames may lie more than G frames apart, because structure from motion chains neighbours and a
// gap breaks the chain (a 60-frame real orbit with N = 30 kept clusters from NMS + top-N and
// registered 14 of 30). Each too-wide gap gets its best frame that splits it, and the
// lowest-scored kept frame whose removal opens no gap makes room ("spacing"). This file is pure arithmetic on scores (no images), so it is tested
// exhaustively on hand-made score tables.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/util/json.h"

namespace plantnerf::frames {

// How frames are chosen.
enum class SelectionStrategy {
  kVisar,    // scores + hard rules + NMS + top-N (the method)
  kUniform,  // N evenly spaced frames, first and last included (the paper's ablation baseline)
};

// "visar" or "uniform".
std::string StrategyName(SelectionStrategy strategy);
// Parses "visar" / "uniform"; throws UserError naming `where` otherwise.
SelectionStrategy ParseStrategy(const std::string& name, const std::string& where);

// How raw scores are mapped to [0, 1] over the video.
enum class ScoreNormalization {
  kRobustMinMax,  // (x − p5) / (p95 − p5), clamped to [0, 1]
  kRank,          // rank / (T − 1), ties share their mean rank
};

// "robust_minmax" or "rank".
std::string NormalizationName(ScoreNormalization normalization);
// Parses "robust_minmax" / "rank"; throws UserError naming `where` otherwise.
ScoreNormalization ParseNormalization(const std::string& name, const std::string& where);

// Every option of the frame-selection stage.
struct FrameSelectionOptions {
  // Frames to keep (N). At least 3: structure from motion needs three views.
  int num_frames = 30;
  // visar (default) or uniform.
  SelectionStrategy strategy = SelectionStrategy::kVisar;
  // α1, α2, α3: weights of sharpness, motion and coverage. Non-negative, sum > 0. Default
  // 0.4 / 0.3 / 0.3 (paper Eq. 1).
  std::array<double, 3> weights = {0.4, 0.3, 0.3};
  // ω: kept frames are at least this many frames apart (temporal NMS window). Default 5; 1
  // disables suppression.
  int nms_window = 5;
  // Normalisation of each raw score over the video. Default robust min-max.
  ScoreNormalization normalization = ScoreNormalization::kRobustMinMax;

  // Sharpness (variance of the Laplacian) is measured on the grey frame downscaled so that its
  // longer side is at most this many pixels (default 640; 0 = full resolution).
  int sharpness_max_side = 640;
  // Optical flow (Farneback) and the homography are computed on the grey frame downscaled to at
  // most this longer side (default 160 px: Farneback is most of the scoring time, and 160 px
  // still resolves 0.1 % of the width in motion).
  int flow_max_side = 160;
  // ψ_coverage of frame t is ‖H(t ← t−span) − I‖_F, the homography from frame t−span to frame t
  // (composed from consecutive ones, in coordinates normalised by half the longer side): how
  // much new view frame t shows relative to the frame `span` steps back. Default 5 (= ω: the
  // nearest earlier frame NMS lets be kept with t). 1 = the previous frame.
  int coverage_span = 5;

  // A frame whose 90th-percentile flow magnitude since the previous frame (motion_p90) is below
  // max(duplicate_max_motion, duplicate_relative_motion · the video's median motion_p90) is a
  // duplicate. In fractions of the frame width per frame. Default 0.001 (0.64 px at 640 px). The
  // percentile, not the mean, so that a small object turning in front of a still background is
  // not taken for a still frame.
  double duplicate_max_motion = 0.001;
  // Relative part of the duplicate threshold (fraction of the median motion_p90). Default 0.1.
  double duplicate_relative_motion = 0.1;
  // A frame whose sharpness is below blur_ratio × the median sharpness of the frames within
  // ±blur_window of it is blurred. Default 0.5; 0 disables the rule.
  double blur_ratio = 0.5;
  // Half-width of the local window for the blur rule, in frames. Default 7.
  int blur_window = 7;
  // When NMS and the hard rules leave fewer than N candidates, fill up with the best
  // NMS-suppressed frames (never with duplicates or blurred frames). Default true; the summary
  // says when it happened.
  bool relax_nms_when_short = true;
  // G: neighbouring kept frames (and the first / last kept frame from the video's ends) lie at
  // most this many frames apart, where usable frames allow. 0 (default): automatic,
  // ceil(1.5 · frames / N), so kept frames stay spread over the whole video; a value ≥ the
  // number of frames turns the rule off.
  int max_gap = 0;

  // Worker threads for scoring (0 = all cores). Results do not depend on it.
  int num_threads = 0;
  // Frames decoded per scoring batch (memory: batch × one frame). Default 32.
  int batch_size = 32;
  // Image format of the written frames: "png" (default, lossless) or "jpg".
  std::string image_format = "png";

  // True when every option is in range; otherwise false with a message naming the option, its
  // value and the valid range in `error`.
  bool IsValid(std::string* error) const;
  // The options as JSON (written into selection.json and project.json).
  Json ToJson() const;
};

// Raw (un-normalised) scores of one decoded frame.
struct RawFrameScores {
  // Index of the frame in the video (0-based decode order).
  int64_t index = 0;
  // Variance of the Laplacian of the grey frame (at sharpness_max_side). Higher = sharper.
  double sharpness = 0.0;
  // Mean Farneback flow magnitude to the previous frame, as a fraction of the frame width.
  // Not measured for the first frame (`has_previous` false).
  double motion = 0.0;
  // 90th percentile of the flow magnitude, fraction of the frame width: large when any part of
  // the view moved (an object turned in front of a static background), ~0 for a duplicate.
  double motion_p90 = 0.0;
  // ‖H(t ← t−1) − I‖_F of the homography fitted to the flow, normalised coordinates.
  double step_homography = 0.0;
  // ‖H(t ← t−span) − I‖_F (filled in by ComposeCoverage).
  double coverage = 0.0;
  // False for the first frame (no motion or homography measured).
  bool has_previous = false;
  // Row-major 3×3 homography from the previous frame to this one (identity for the first).
  std::array<double, 9> homography_from_previous = {1, 0, 0, 0, 1, 0, 0, 0, 1};
};

// Fills `coverage` of every frame from the consecutive homographies: the product over the last
// `span` steps (fewer at the start of the video).
void ComposeCoverage(int span, std::vector<RawFrameScores>* scores);

// Why a frame was kept or dropped.
enum class FrameVerdict {
  kKept,       // selected
  kDuplicate,  // no motion since the previous frame
  kBlurred,    // far less sharp than its neighbours
  kNms,        // a better kept frame lies closer than ω
  kRank,       // eligible, but N better frames were kept
  kUniform,    // uniform strategy: not on the evenly spaced grid
  kSpacing,    // dropped to make room for a frame that closes a gap wider than max_gap
};

// "kept", "duplicate", "blurred", "nms", "rank", "uniform", "spacing".
std::string VerdictName(FrameVerdict verdict);

// The decision about one frame, with everything that led to it.
struct FrameDecision {
  // The raw scores.
  RawFrameScores raw;
  // ψ_sharp, ψ_motion, ψ_coverage: the raw scores normalised to [0, 1] over the video.
  double sharpness = 0.0;
  double motion = 0.0;
  double coverage = 0.0;
  // s = α1 ψ_sharp + α2 ψ_motion + α3 ψ_coverage.
  double score = 0.0;
  // Kept or why not.
  FrameVerdict verdict = FrameVerdict::kRank;
  // True when the frame was kept only because NMS was relaxed (too few candidates).
  bool kept_by_relaxed_nms = false;
  // True when the frame was kept to close a gap wider than max_gap.
  bool kept_for_spacing = false;
};

// The outcome of selecting from a table of scores.
struct SelectionResult {
  // One decision per input frame, in frame order.
  std::vector<FrameDecision> decisions;
  // Indices (into `decisions`) of the kept frames, ascending.
  std::vector<int64_t> kept;
  // Duplicate and blurred counts.
  int num_duplicates = 0;
  int num_blurred = 0;
  // True when NMS had to be relaxed to reach N.
  bool nms_relaxed = false;
  // G used by the spacing rule, the frames it added, and the widest gap left between
  // neighbouring kept frames (in frames).
  int max_gap = 0;
  int spacing_added = 0;
  int widest_gap = 0;
  // Empty, or why fewer than N frames were kept.
  std::string message;
};

// G of the spacing rule for a video of `num_decoded` frames: options.max_gap, or when 0
// ceil(1.5 · num_decoded / num_frames).
int ResolvedMaxGap(const FrameSelectionOptions& options, int64_t num_decoded);

// Maps `values` to [0, 1] with `normalization` (robust min-max: constant input → all 0).
std::vector<double> NormalizeScores(const std::vector<double>& values,
                                    ScoreNormalization normalization);

// Chooses frames from raw scores (frame order, `coverage` already composed) with
// options.strategy. Requires valid options. Keeps min(N, eligible) frames; throws UserError when
// N exceeds the number of frames, or when fewer than 3 frames can be kept (e.g. a video whose
// frames are all identical).
SelectionResult SelectFromScores(const std::vector<RawFrameScores>& scores,
                                 const FrameSelectionOptions& options);

}  // namespace plantnerf::frames
