// Issue #3 acceptance 1: a generated video of a textured scene seen by a moving camera, with
// injected blurred frames and duplicated (static) frames. At N = 15 no blurred and no duplicate
// frame is selected, kept frames are at least ω apart, and the scores are reproducible.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <set>

#include "core/frames/frame_scores.h"
#include "core/frames/frame_source.h"
#include "core/frames/select_frames.h"
#include "core/util/json.h"
#include "core/util/progress.h"
#include "tests/testing.h"

namespace plantnerf::frames {
namespace {
namespace fs = std::filesystem;

constexpr int kFrames = 150;
constexpr int kWidth = 320;
constexpr int kHeight = 240;
const std::set<int> kBlurred = {12, 27, 44, 45, 71, 98, 123, 140};
const std::set<int> kDuplicates = {35, 36, 37, 38, 83, 110};  // copies of the frame before

// A large random texture: multi-scale noise plus shapes, so every view has detail at all scales.
cv::Mat MakeTexture(int width, int height, uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat texture(height, width, CV_32FC3, cv::Scalar(0.5, 0.5, 0.5));
  for (int scale : {64, 16, 4}) {
    cv::Mat noise(height / scale + 1, width / scale + 1, CV_32FC3);
    rng.fill(noise, cv::RNG::UNIFORM, cv::Scalar::all(-0.25), cv::Scalar::all(0.25));
    cv::Mat up;
    cv::resize(noise, up, texture.size(), 0, 0, cv::INTER_CUBIC);
    texture += up;
  }
  cv::Mat out;
  texture.convertTo(out, CV_8UC3, 255.0);
  for (int k = 0; k < 400; ++k) {
    const cv::Point c(rng.uniform(0, width), rng.uniform(0, height));
    const cv::Scalar colour(rng.uniform(0, 255), rng.uniform(0, 255), rng.uniform(0, 255));
    if (k % 2 == 0) {
      cv::circle(out, c, rng.uniform(3, 25), colour, -1, cv::LINE_AA);
    } else {
      cv::rectangle(out, c, c + cv::Point(rng.uniform(4, 40), rng.uniform(4, 40)), colour, -1);
    }
  }
  return out;
}

// The frames of a camera sweeping over the texture: translation, a slow rotation and zoom
// (a homography per frame), plus the injected blurred and duplicated frames.
std::vector<cv::Mat> MakeFrames() {
  const cv::Mat texture = MakeTexture(1400, 1000, testing::kTestSeed);
  std::vector<cv::Mat> frames;
  for (int t = 0; t < kFrames; ++t) {
    if (kDuplicates.count(t) > 0) {
      frames.push_back(frames.back().clone());
      continue;
    }
    // Speed varies (slow, fast, slow) like a hand-held sweep.
    const double s = t + 0.4 * std::sin(t * 0.07) * 10.0;
    const double cx = 300.0 + 5.0 * s;
    const double cy = 400.0 + 120.0 * std::sin(s * 0.02);
    const double angle = 0.15 * std::sin(s * 0.015);
    const double zoom = 1.0 + 0.1 * std::sin(s * 0.011);
    const double c = std::cos(angle) / zoom, sn = std::sin(angle) / zoom;
    // frame pixel (u, v) -> texture point
    // (cx + c·(u − w/2) − sn·(v − h/2), cy + sn·(u − w/2) + c·(v − h/2)).
    cv::Matx33d texture_from_frame(c, -sn, cx - c * kWidth / 2 + sn * kHeight / 2,  //
                                   sn, c, cy - sn * kWidth / 2 - c * kHeight / 2,   //
                                   0, 0, 1);
    cv::Mat frame;
    cv::warpPerspective(texture, frame, cv::Mat(texture_from_frame), cv::Size(kWidth, kHeight),
                        cv::INTER_LINEAR | cv::WARP_INVERSE_MAP);
    if (kBlurred.count(t) > 0) cv::GaussianBlur(frame, frame, cv::Size(0, 0), 2.5);
    frames.push_back(frame);
  }
  return frames;
}

void WriteFolder(const std::vector<cv::Mat>& frames, const fs::path& dir) {
  fs::create_directories(dir);
  for (size_t i = 0; i < frames.size(); ++i) {
    ASSERT_TRUE(cv::imwrite((dir / fmt::format("img_{:04d}.png", i)).string(), frames[i]));
  }
}

Json ReadSelection(const fs::path& dir) { return ReadJsonFile(dir / "selection.json"); }

class SyntheticVideo : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    SetDefaultProgressOutput(ProgressOutput::kSilent);
    frames_ = new std::vector<cv::Mat>(MakeFrames());
    folder_ = new testing::TempDir();
    WriteFolder(*frames_, images());
  }
  static void TearDownTestSuite() {
    delete frames_;
    delete folder_;
    frames_ = nullptr;
    folder_ = nullptr;
  }
  // The frames as a PNG folder, written once for the suite.
  static fs::path images() { return folder_->path() / "images"; }
  static std::vector<cv::Mat>* frames_;
  static testing::TempDir* folder_;
};
std::vector<cv::Mat>* SyntheticVideo::frames_ = nullptr;
testing::TempDir* SyntheticVideo::folder_ = nullptr;

void ExpectGoodSelection(const FrameSelectionSummary& summary, const Json& selection,
                         const fs::path& out, const std::string& format) {
  ASSERT_EQ(summary.num_selected, 15);
  ASSERT_EQ(summary.num_decoded, kFrames);
  EXPECT_FALSE(summary.nms_relaxed);
  for (int64_t k : summary.selected) {
    EXPECT_EQ(kBlurred.count(static_cast<int>(k)), 0u) << "blurred frame " << k << " selected";
    EXPECT_EQ(kDuplicates.count(static_cast<int>(k)), 0u) << "duplicate " << k << " selected";
    EXPECT_TRUE(fs::exists(out / FrameFileName(k, format))) << k;
  }
  for (size_t k = 1; k < summary.selected.size(); ++k) {
    EXPECT_GE(summary.selected[k] - summary.selected[k - 1], 5);
  }
  // Every injected frame is dropped for the right reason.
  const Json& frames = selection.at("frames");
  ASSERT_EQ(frames.size(), static_cast<size_t>(kFrames));
  for (int t : kBlurred) EXPECT_EQ(frames[t].at("reason"), "blurred") << t;
  for (int t : kDuplicates) EXPECT_EQ(frames[t].at("reason"), "duplicate") << t;
  // Nothing else is called blurred or a duplicate (the rules are not trigger-happy).
  int blurred = 0, duplicates = 0;
  for (const auto& f : frames) {
    blurred += f.at("reason") == "blurred";
    duplicates += f.at("reason") == "duplicate";
  }
  EXPECT_EQ(blurred, static_cast<int>(kBlurred.size()));
  EXPECT_EQ(duplicates, static_cast<int>(kDuplicates.size()));
}

TEST_F(SyntheticVideo, ImageFolderSelectsNoBlurredAndNoDuplicateFrame) {
  testing::TempDir dir;
  FrameSelectionOptions options;
  options.num_frames = 15;
  const auto summary = SelectFrames(images(), dir / "frames", options);
  ExpectGoodSelection(summary, ReadSelection(dir / "frames"), dir / "frames", "png");
  // Exactly the N frames and selection.json were written.
  EXPECT_EQ(testing::ListFiles(dir / "frames").size(), 16u);
  // The written frame is the source frame, losslessly.
  const cv::Mat written =
      cv::imread((dir / "frames" / FrameFileName(summary.selected[3], "png")).string());
  EXPECT_EQ(cv::norm(written, (*frames_)[summary.selected[3]], cv::NORM_INF), 0.0);
}

TEST_F(SyntheticVideo, ScoresAreReproducibleAcrossRunsAndThreadCounts) {
  testing::TempDir dir;
  FrameSelectionOptions options;
  options.num_frames = 15;
  options.num_threads = 2;
  SelectFrames(images(), dir / "a", options);
  SelectFrames(images(), dir / "b", options);
  options.num_threads = 1;
  options.batch_size = 7;
  SelectFrames(images(), dir / "c", options);
  const Json a = ReadSelection(dir / "a"), b = ReadSelection(dir / "b"),
             c = ReadSelection(dir / "c");
  EXPECT_EQ(a.at("frames"), b.at("frames"));
  EXPECT_EQ(a.at("frames"), c.at("frames"));
  EXPECT_EQ(a.at("selected"), c.at("selected"));
}

TEST_F(SyntheticVideo, EncodedVideoSelectsNoBlurredAndNoDuplicateFrame) {
  testing::TempDir dir;
  const fs::path video = dir / "sweep.avi";
  {
    cv::VideoWriter writer(video.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30.0,
                           cv::Size(kWidth, kHeight));
    ASSERT_TRUE(writer.isOpened());
    for (const auto& f : *frames_) writer.write(f);
  }
  FrameSelectionOptions options;
  options.num_frames = 15;
  options.image_format = "jpg";
  const auto summary = SelectFrames(video, dir / "frames", options);
  ExpectGoodSelection(summary, ReadSelection(dir / "frames"), dir / "frames", "jpg");
}

TEST_F(SyntheticVideo, UniformStrategyIgnoresScores) {
  testing::TempDir dir;
  FrameSelectionOptions options;
  options.num_frames = 15;
  options.strategy = SelectionStrategy::kUniform;
  const auto summary = SelectFrames(images(), dir / "frames", options);
  ASSERT_EQ(summary.num_selected, 15);
  EXPECT_EQ(summary.selected.front(), 0);
  EXPECT_EQ(summary.selected.back(), kFrames - 1);
  EXPECT_EQ(ReadSelection(dir / "frames").at("frames")[1].at("reason"), "uniform");
}

TEST_F(SyntheticVideo, RerunRemovesStaleFrames) {
  testing::TempDir dir;
  FrameSelectionOptions options;
  options.num_frames = 15;
  SelectFrames(images(), dir / "frames", options);
  options.num_frames = 5;
  SelectFrames(images(), dir / "frames", options);
  EXPECT_EQ(testing::ListFiles(dir / "frames").size(), 6u);
}

TEST_F(SyntheticVideo, ScorersSeeBlurAndStillness) {
  FrameSelectionOptions options;
  const PreparedFrame a = PrepareFrame((*frames_)[34], options);
  const PreparedFrame b = PrepareFrame((*frames_)[35], options);  // duplicate of 34
  const PreparedFrame c = PrepareFrame((*frames_)[40], options);
  const PreparedFrame blurred = PrepareFrame((*frames_)[44], options);
  const RawFrameScores same = ScorePair(&a, b, 35);
  const RawFrameScores moved = ScorePair(&a, c, 40);
  EXPECT_LT(same.motion_p90, 1e-4);
  EXPECT_LT(same.step_homography, 1e-3);
  EXPECT_GT(moved.motion, 0.01);  // 6 frames of ≥ 5 px/frame at 320 px
  EXPECT_GT(moved.step_homography, 0.05);
  EXPECT_LT(LaplacianVariance(blurred.grey_sharpness), 0.2 * LaplacianVariance(a.grey_sharpness));
}

// Speed of decode + scoring (the stage's first pass) at 640×480, recorded in the log.
TEST_F(SyntheticVideo, ScoringSpeedAt640x480) {
  testing::TempDir dir;
  const fs::path video = dir / "vga.avi";
  {
    cv::VideoWriter writer(video.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30.0,
                           cv::Size(640, 480));
    ASSERT_TRUE(writer.isOpened());
    for (int i = 0; i < 120; ++i) {
      cv::Mat big;
      cv::resize((*frames_)[i], big, cv::Size(640, 480));
      writer.write(big);
    }
  }
  FrameSelectionOptions options;
  options.num_threads = 2;
  auto source = OpenFrameSource(video);
  ScoringStats stats;
  const auto scores = ScoreFrames(source.get(), options, nullptr, &stats);
  ASSERT_EQ(scores.size(), 120u);
  const double fps = stats.num_frames / stats.total_seconds;
  std::printf("scoring 640x480: %.1f frames/s (decode %.2f s, score %.2f s, 2 threads)\n", fps,
              stats.decode_seconds, stats.score_seconds);
  // Loose bound (shared CI machine); the documented figure is in docs/performance.md.
  EXPECT_GT(fps, 10.0);
}

}  // namespace
}  // namespace plantnerf::frames
