#include "core/frames/frame_scores.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "core/util/check.h"
#include "core/util/threads.h"

namespace plantnerf::frames {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

cv::Mat DownscaleTo(const cv::Mat& grey, int max_side) {
  const int side = std::max(grey.cols, grey.rows);
  if (max_side <= 0 || side <= max_side) return grey;
  const double scale = static_cast<double>(max_side) / side;
  const cv::Size size(std::max(1, static_cast<int>(std::lround(grey.cols * scale))),
                      std::max(1, static_cast<int>(std::lround(grey.rows * scale))));
  cv::Mat out;
  cv::resize(grey, out, size, 0, 0, cv::INTER_AREA);
  return out;
}

// Restores OpenCV's own thread count when scoring ends: each worker runs single-threaded OpenCV
// calls, so the pool does not oversubscribe the cores.
class ScopedOpenCvThreads {
 public:
  explicit ScopedOpenCvThreads(int n) : previous_(cv::getNumThreads()) { cv::setNumThreads(n); }
  ~ScopedOpenCvThreads() { cv::setNumThreads(previous_); }
  ScopedOpenCvThreads(const ScopedOpenCvThreads&) = delete;
  ScopedOpenCvThreads& operator=(const ScopedOpenCvThreads&) = delete;

 private:
  int previous_;
};

}  // namespace

PreparedFrame PrepareFrame(const cv::Mat& bgr, const FrameSelectionOptions& options) {
  THROW_CHECK(!bgr.empty());
  cv::Mat grey;
  if (bgr.channels() == 3) {
    cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  } else if (bgr.channels() == 4) {
    cv::cvtColor(bgr, grey, cv::COLOR_BGRA2GRAY);
  } else {
    grey = bgr;
  }
  if (grey.depth() != CV_8U) grey.convertTo(grey, CV_8U);
  PreparedFrame frame;
  frame.grey_sharpness = DownscaleTo(grey, options.sharpness_max_side);
  frame.grey_flow = DownscaleTo(frame.grey_sharpness, options.flow_max_side);
  return frame;
}

double LaplacianVariance(const cv::Mat& grey) {
  cv::Mat laplacian;
  cv::Laplacian(grey, laplacian, CV_32F, 1);
  cv::Scalar mean, stddev;
  cv::meanStdDev(laplacian, mean, stddev);
  return stddev[0] * stddev[0];
}

RawFrameScores ScorePair(const PreparedFrame* previous, const PreparedFrame& current,
                         int64_t index) {
  RawFrameScores scores;
  scores.index = index;
  scores.sharpness = LaplacianVariance(current.grey_sharpness);
  if (previous == nullptr) return scores;
  const cv::Mat& a = previous->grey_flow;
  const cv::Mat& b = current.grey_flow;
  THROW_CHECK_MSG(a.size() == b.size(), "frame {} changed size", index);
  scores.has_previous = true;

  cv::Mat flow;
  cv::calcOpticalFlowFarneback(a, b, flow, /*pyr_scale=*/0.5, /*levels=*/3, /*winsize=*/13,
                               /*iterations=*/3, /*poly_n=*/5, /*poly_sigma=*/1.1, /*flags=*/0);
  std::vector<float> magnitudes(flow.total());
  double magnitude_sum = 0.0;
  size_t k = 0;
  for (int y = 0; y < flow.rows; ++y) {
    const cv::Point2f* row = flow.ptr<cv::Point2f>(y);
    for (int x = 0; x < flow.cols; ++x) {
      magnitudes[k] = std::sqrt(row[x].x * row[x].x + row[x].y * row[x].y);
      magnitude_sum += magnitudes[k++];
    }
  }
  scores.motion = magnitude_sum / (static_cast<double>(flow.total()) * flow.cols);
  auto p90 = magnitudes.begin() + static_cast<std::ptrdiff_t>(0.9 * (magnitudes.size() - 1));
  std::nth_element(magnitudes.begin(), p90, magnitudes.end());
  scores.motion_p90 = static_cast<double>(*p90) / flow.cols;

  // Homography from the flow on a grid, in coordinates centred on the image and divided by half
  // the longer side (so ‖H − I‖_F does not depend on the resolution).
  const double half = 0.5 * std::max(flow.cols, flow.rows);
  const double cx = 0.5 * flow.cols;
  const double cy = 0.5 * flow.rows;
  const int step = std::max(4, std::max(flow.cols, flow.rows) / 24);
  std::vector<cv::Point2f> src, dst;
  for (int y = step / 2; y < flow.rows; y += step) {
    for (int x = step / 2; x < flow.cols; x += step) {
      const cv::Point2f f = flow.at<cv::Point2f>(y, x);
      const float tx = static_cast<float>(x) + f.x;
      const float ty = static_cast<float>(y) + f.y;
      if (tx < 0 || ty < 0 || tx > flow.cols - 1 || ty > flow.rows - 1) continue;
      src.emplace_back(static_cast<float>((x - cx) / half), static_cast<float>((y - cy) / half));
      dst.emplace_back(static_cast<float>((tx - cx) / half), static_cast<float>((ty - cy) / half));
    }
  }
  if (src.size() >= 8) {
    cv::Mat h = cv::findHomography(src, dst, cv::RANSAC, /*ransacReprojThreshold=*/2.0 / half);
    if (h.empty()) h = cv::findHomography(src, dst, 0);
    if (!h.empty() && std::abs(h.at<double>(2, 2)) > 1e-12) {
      h /= h.at<double>(2, 2);
      bool finite = true;
      for (int k = 0; k < 9; ++k) finite = finite && std::isfinite(h.at<double>(k / 3, k % 3));
      if (finite) {
        for (int k = 0; k < 9; ++k) scores.homography_from_previous[k] = h.at<double>(k / 3, k % 3);
      }
    }
  }
  double frob = 0.0;
  for (int k = 0; k < 9; ++k) {
    const double d = scores.homography_from_previous[k] - ((k % 4 == 0) ? 1.0 : 0.0);
    frob += d * d;
  }
  scores.step_homography = std::sqrt(frob);
  return scores;
}

std::vector<RawFrameScores> ScoreFrames(FrameSource* source, const FrameSelectionOptions& options,
                                        ProgressReporter* progress, ScoringStats* stats) {
  THROW_CHECK(source != nullptr);
  std::string error;
  THROW_CHECK_MSG(options.IsValid(&error), "{}", error);
  const auto start = Clock::now();
  ScoringStats local_stats;
  ThreadPool pool(options.num_threads);
  local_stats.num_threads = pool.num_threads();
  ScopedOpenCvThreads opencv_threads(1);

  std::vector<RawFrameScores> scores;
  PreparedFrame carry;  // last frame of the previous batch
  bool have_carry = false;
  cv::Size frame_size;
  const size_t batch_size = static_cast<size_t>(options.batch_size);
  std::vector<cv::Mat> bgr(batch_size);
  std::vector<PreparedFrame> prepared(batch_size);
  std::vector<RawFrameScores> batch_scores(batch_size);
  bool done = false;
  while (!done) {
    auto decode_start = Clock::now();
    size_t count = 0;
    while (count < batch_size) {
      if (!source->Next(&bgr[count])) {
        done = true;
        break;
      }
      if (scores.empty() && count == 0 && !have_carry) frame_size = bgr[0].size();
      if (bgr[count].size() != frame_size) {
        throw UserError(source->Describe(),
                        fmt::format("frame {} changed size", scores.size() + count),
                        fmt::format("{}x{}", bgr[count].cols, bgr[count].rows),
                        fmt::format("{}x{}", frame_size.width, frame_size.height));
      }
      ++count;
    }
    local_stats.decode_seconds += SecondsSince(decode_start);
    if (count == 0) break;

    const auto score_start = Clock::now();
    const int64_t first_index = static_cast<int64_t>(scores.size());
    pool.ParallelFor(0, static_cast<int64_t>(count), [&](int64_t begin, int64_t end, int) {
      for (int64_t i = begin; i < end; ++i) {
        prepared[i] = PrepareFrame(bgr[i], options);
      }
    });
    pool.ParallelFor(0, static_cast<int64_t>(count), [&](int64_t begin, int64_t end, int) {
      for (int64_t i = begin; i < end; ++i) {
        const PreparedFrame* previous = i > 0 ? &prepared[i - 1] : (have_carry ? &carry : nullptr);
        batch_scores[i] = ScorePair(previous, prepared[i], first_index + i);
      }
    });
    for (size_t i = 0; i < count; ++i) scores.push_back(batch_scores[i]);
    carry = prepared[count - 1];
    have_carry = true;
    local_stats.score_seconds += SecondsSince(score_start);
    if (progress != nullptr) progress->Add(static_cast<int64_t>(count));
  }
  if (scores.empty()) {
    throw UserError(source->Describe(), "no frame could be decoded", "0 frames",
                    "a video or folder with at least 3 frames");
  }
  ComposeCoverage(options.coverage_span, &scores);
  local_stats.num_frames = static_cast<int64_t>(scores.size());
  local_stats.width = frame_size.width;
  local_stats.height = frame_size.height;
  local_stats.total_seconds = SecondsSince(start);
  if (stats != nullptr) *stats = local_stats;
  return scores;
}

}  // namespace plantnerf::frames
