// Issue #3 acceptance 4: corrupt, empty, zero-length and non-video files, N larger than the
// frame count, N < 3, and a video whose frames are all identical each give a clear error (a
// UserError naming the input and what was expected) or a documented result — and never leave
// partial output.
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/frames/frame_source.h"
#include "core/frames/select_frames.h"
#include "core/util/check.h"
#include "core/util/progress.h"
#include "tests/testing.h"

namespace plantnerf::frames {
namespace {
namespace fs = std::filesystem;

// A textured frame shifted by `shift` pixels (so consecutive frames differ).
cv::Mat TexturedFrame(int shift, int width = 160, int height = 120) {
  cv::Mat big(height, width + 400, CV_8UC3);
  cv::RNG rng(7);
  rng.fill(big, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(255));
  cv::GaussianBlur(big, big, cv::Size(0, 0), 1.0);
  return big(cv::Rect(shift, 0, width, height)).clone();
}

void WriteFile(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
}

// Runs SelectFrames and returns the UserError message ("" if it did not throw one).
std::string SelectError(const fs::path& input, const fs::path& output, int n = 15) {
  FrameSelectionOptions options;
  options.num_frames = n;
  try {
    SelectFrames(input, output, options);
  } catch (const UserError& e) {
    return e.what();
  }
  return "";
}

void ExpectContains(const std::string& message, const std::string& part) {
  EXPECT_NE(message.find(part), std::string::npos) << "message: \"" << message << "\"";
}

class BadInput : public ::testing::Test {
 protected:
  void SetUp() override { SetDefaultProgressOutput(ProgressOutput::kSilent); }
  testing::TempDir dir_;
};

TEST_F(BadInput, MissingPath) {
  const std::string error = SelectError(dir_ / "nope.mp4", dir_ / "out");
  ExpectContains(error, "nope.mp4");
  ExpectContains(error, "no such file");
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(BadInput, ZeroLengthFile) {
  WriteFile(dir_ / "empty.mp4", "");
  const std::string error = SelectError(dir_ / "empty.mp4", dir_ / "out");
  ExpectContains(error, "empty.mp4");
  ExpectContains(error, "empty");
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(BadInput, NonVideoFile) {
  WriteFile(dir_ / "notes.txt", "these are my notes about the plant\n");
  const std::string error = SelectError(dir_ / "notes.txt", dir_ / "out");
  ExpectContains(error, "notes.txt");
  ExpectContains(error, "cannot open as a video");
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(BadInput, CorruptVideoBytes) {
  std::string bytes(200000, '\0');
  cv::RNG rng(3);
  for (char& c : bytes) c = static_cast<char>(rng.uniform(0, 256));
  WriteFile(dir_ / "corrupt.mp4", bytes);
  const std::string error = SelectError(dir_ / "corrupt.mp4", dir_ / "out");
  ExpectContains(error, "corrupt.mp4");
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

// A video cut off in the middle: documented result — the frames before the cut are used (or,
// when the container index is lost, a clear error); never a crash.
TEST_F(BadInput, TruncatedVideo) {
  const fs::path video = dir_ / "cut.avi";
  {
    cv::VideoWriter writer(video.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30.0,
                           cv::Size(160, 120));
    ASSERT_TRUE(writer.isOpened());
    for (int i = 0; i < 60; ++i) writer.write(TexturedFrame(3 * i));
  }
  const auto size = fs::file_size(video);
  fs::resize_file(video, size / 2);
  FrameSelectionOptions options;
  options.num_frames = 5;
  try {
    const auto summary = SelectFrames(video, dir_ / "out", options);
    EXPECT_LT(summary.num_decoded, 60);
    EXPECT_GE(summary.num_decoded, 5);
    EXPECT_EQ(summary.num_selected, 5);
  } catch (const UserError& e) {
    ExpectContains(e.what(), "cut.avi");
  }
}

TEST_F(BadInput, EmptyFolder) {
  fs::create_directories(dir_ / "images");
  WriteFile(dir_ / "images" / "readme.txt", "no images here");
  const std::string error = SelectError(dir_ / "images", dir_ / "out");
  ExpectContains(error, "no images");
  ExpectContains(error, ".png");
}

TEST_F(BadInput, CorruptImageInFolder) {
  fs::create_directories(dir_ / "images");
  for (int i = 0; i < 5; ++i) {
    cv::imwrite((dir_ / "images" / fmt::format("{:03d}.png", i)).string(), TexturedFrame(4 * i));
  }
  WriteFile(dir_ / "images" / "003.png", "not a png");
  const std::string error = SelectError(dir_ / "images", dir_ / "out", 3);
  ExpectContains(error, "003.png");
  ExpectContains(error, "cannot decode image");
  EXPECT_FALSE(fs::exists(dir_ / "out" / "selection.json"));
}

TEST_F(BadInput, ImageOfAnotherSizeInFolder) {
  fs::create_directories(dir_ / "images");
  for (int i = 0; i < 5; ++i) {
    cv::imwrite((dir_ / "images" / fmt::format("{:03d}.png", i)).string(),
                TexturedFrame(4 * i, i == 2 ? 200 : 160));
  }
  const std::string error = SelectError(dir_ / "images", dir_ / "out", 3);
  ExpectContains(error, "002.png");
  ExpectContains(error, "size");
}

TEST_F(BadInput, MoreFramesAskedThanTheVideoHas) {
  fs::create_directories(dir_ / "images");
  for (int i = 0; i < 10; ++i) {
    cv::imwrite((dir_ / "images" / fmt::format("{:03d}.png", i)).string(), TexturedFrame(5 * i));
  }
  const std::string error = SelectError(dir_ / "images", dir_ / "out", 15);
  ExpectContains(error, "num_frames");
  ExpectContains(error, "10 decoded");
  ExpectContains(error, "got 15");
  EXPECT_FALSE(fs::exists(dir_ / "out" / "selection.json"));
}

TEST_F(BadInput, FewerThanThreeFramesAsked) {
  fs::create_directories(dir_ / "images");
  for (int i = 0; i < 10; ++i) {
    cv::imwrite((dir_ / "images" / fmt::format("{:03d}.png", i)).string(), TexturedFrame(5 * i));
  }
  const std::string error = SelectError(dir_ / "images", dir_ / "out", 2);
  ExpectContains(error, "num_frames = 2");
  ExpectContains(error, "at least 3");
}

TEST_F(BadInput, AllIdenticalFrames) {
  const fs::path video = dir_ / "still.avi";
  {
    cv::VideoWriter writer(video.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30.0,
                           cv::Size(160, 120));
    ASSERT_TRUE(writer.isOpened());
    const cv::Mat frame = TexturedFrame(0);
    for (int i = 0; i < 40; ++i) writer.write(frame);
  }
  const std::string error = SelectError(video, dir_ / "out", 15);
  ExpectContains(error, "only 1 usable frame");
  ExpectContains(error, "39 duplicates");
  EXPECT_FALSE(fs::exists(dir_ / "out" / "selection.json"));
}

// A video with a long pause: documented result — fewer than N frames are kept (never a
// duplicate), with a warning in the summary.
TEST_F(BadInput, MostlyStillVideoKeepsFewerFramesWithAWarning) {
  fs::create_directories(dir_ / "images");
  for (int i = 0; i < 40; ++i) {
    const int shift = i < 10 ? 6 * i : 54;  // moves for 10 frames, then stands still
    cv::imwrite((dir_ / "images" / fmt::format("{:03d}.png", i)).string(), TexturedFrame(shift));
  }
  FrameSelectionOptions options;
  options.num_frames = 15;
  const auto summary = SelectFrames(dir_ / "images", dir_ / "out", options);
  EXPECT_EQ(summary.num_duplicates, 30);
  EXPECT_EQ(summary.num_selected, 10);
  for (int64_t k : summary.selected) EXPECT_LT(k, 10);
  ExpectContains(summary.message, "kept 10 of the 15");
}

TEST_F(BadInput, UnwritableOutput) {
  fs::create_directories(dir_ / "images");
  for (int i = 0; i < 10; ++i) {
    cv::imwrite((dir_ / "images" / fmt::format("{:03d}.png", i)).string(), TexturedFrame(5 * i));
  }
  WriteFile(dir_ / "blocker", "a file where the output folder should be");
  const std::string error = SelectError(dir_ / "images", dir_ / "blocker" / "frames", 3);
  ExpectContains(error, "blocker");
}

}  // namespace
}  // namespace plantnerf::frames
