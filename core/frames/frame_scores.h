// The image side of VISAR: the three raw scores of every frame of a sequence.
//   sharpness  variance of the Laplacian of the grey frame
//   motion     mean Farneback optical-flow magnitude to the previous frame (downscaled frame)
//   homography fitted (RANSAC) to the flow vectors on a grid; ‖H − I‖_F is the step novelty
// Decoding is sequential; frames are scored in batches on a ThreadPool. A frame's scores depend
// only on it and its predecessor, so they do not depend on the thread count or the batch size.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "core/frames/frame_selection.h"
#include "core/frames/frame_source.h"
#include "core/util/progress.h"

namespace plantnerf::frames {

// A decoded frame reduced to what scoring needs.
struct PreparedFrame {
  cv::Mat grey_sharpness;  // 8-bit grey at sharpness_max_side
  cv::Mat grey_flow;       // 8-bit grey at flow_max_side
};

// Converts a BGR frame to the grey images used for scoring.
PreparedFrame PrepareFrame(const cv::Mat& bgr, const FrameSelectionOptions& options);

// Variance of the 3×3 Laplacian of an 8-bit grey image.
double LaplacianVariance(const cv::Mat& grey);

// Scores `current` against `previous` (nullptr for the first frame): sharpness, motion and the
// step homography. `coverage` is left 0 (see ComposeCoverage).
RawFrameScores ScorePair(const PreparedFrame* previous, const PreparedFrame& current,
                         int64_t index);

// Timing and counts of a scoring pass.
struct ScoringStats {
  int64_t num_frames = 0;       // frames decoded and scored
  double decode_seconds = 0.0;  // time in the decoder (and colour conversion / downscaling)
  double score_seconds = 0.0;   // time in the scoring batches
  double total_seconds = 0.0;   // wall time of the whole pass
  int num_threads = 1;          // threads used for scoring
  int width = 0;                // decoded frame size
  int height = 0;
};

// Decodes every frame of `source` and scores it; `coverage` is composed with
// options.coverage_span. Reports progress per frame through `progress` (may be null).
// Throws UserError when the source yields no frame.
std::vector<RawFrameScores> ScoreFrames(FrameSource* source, const FrameSelectionOptions& options,
                                        ProgressReporter* progress, ScoringStats* stats);

}  // namespace plantnerf::frames
