// Bridge frames: video frames between the selected ones, decoded and linked in video order for
// COLMAP, or none (nullopt) when the project cannot give them.
#include "core/io/colmap_bridge.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/util/file.h"
#include "core/util/json.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {
namespace fs = std::filesystem;
using testing::TempDir;

// A 10-frame MJPG video whose frame i is uniformly grey 20·i, and frames/ holding the selected
// frames `kept` (named by index) with the selection.json that points at the video.
fs::path MakeProject(const TempDir& tmp, const std::vector<int>& kept) {
  const fs::path video = tmp / "video.avi";
  {
    cv::VideoWriter writer(video.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10.0,
                           cv::Size(64, 48));
    EXPECT_TRUE(writer.isOpened());
    for (int i = 0; i < 10; ++i) writer.write(cv::Mat(48, 64, CV_8UC3, cv::Scalar::all(20 * i)));
  }
  const fs::path frames = tmp / "project/frames";
  fs::create_directories(frames);
  for (int i : kept) {
    cv::imwrite((frames / fmt::format("{:06d}.png", i)).string(),
                cv::Mat(48, 64, CV_8UC3, cv::Scalar::all(20 * i)));
  }
  WriteJsonFile(frames / "selection.json", {{"summary", {{"source", video.string()}}}});
  return frames;
}

std::vector<std::string> Names(const std::vector<int>& indices) {
  std::vector<std::string> names;
  for (int i : indices) names.push_back(fmt::format("{:06d}.png", i));
  return names;
}

TEST(BridgeFrames, OnePerGapInVideoOrder) {
  TempDir tmp;
  const fs::path frames = MakeProject(tmp, {0, 4, 9});
  const auto bridge = PrepareBridgeFrames(frames, Names({0, 4, 9}), tmp / "ws", 1);
  ASSERT_TRUE(bridge.has_value());
  EXPECT_EQ(bridge->num_bridge, 2);
  EXPECT_EQ(bridge->names, Names({0, 2, 4, 6, 9}));
  EXPECT_EQ(bridge->selected, (std::set<std::string>{"000000.png", "000004.png", "000009.png"}));
  // Every name is in the one image folder; a bridge frame is the decoded video frame.
  for (const auto& name : bridge->names) EXPECT_TRUE(fs::exists(bridge->image_dir / name)) << name;
  const cv::Mat six = cv::imread((bridge->image_dir / "000006.png").string());
  ASSERT_FALSE(six.empty());
  EXPECT_EQ(six.cols, 64);
  EXPECT_NEAR(cv::mean(six)[0], 120.0, 8.0);  // frame 6, MJPG-compressed grey 120
  EXPECT_TRUE(fs::is_symlink(bridge->image_dir / "000004.png"));
}

TEST(BridgeFrames, SeveralPerGapAndNoneForAdjacentFrames) {
  TempDir tmp;
  const fs::path frames = MakeProject(tmp, {0, 1, 5});
  const auto bridge = PrepareBridgeFrames(frames, Names({0, 1, 5}), tmp / "ws", 2);
  ASSERT_TRUE(bridge.has_value());
  EXPECT_EQ(bridge->names, Names({0, 1, 2, 3, 5}));  // gap 1..5 holds 2, 3, 4: two evenly spaced
  EXPECT_EQ(bridge->num_bridge, 2);
}

TEST(BridgeFrames, NoneWhenTheProjectCannotGiveThem) {
  TempDir tmp;
  const fs::path frames = MakeProject(tmp, {0, 4});
  EXPECT_FALSE(PrepareBridgeFrames(frames, Names({0, 4}), tmp / "ws", 0).has_value());  // off
  EXPECT_FALSE(PrepareBridgeFrames(frames, {"a.png", "b.png"}, tmp / "ws", 1).has_value());
  const fs::path no_gap = MakeProject(tmp, {3, 4});
  EXPECT_FALSE(PrepareBridgeFrames(no_gap, Names({3, 4}), tmp / "ws", 1).has_value());
  WriteJsonFile(frames / "selection.json", {{"summary", {{"source", (tmp / "gone.mp4").string()}}}});
  EXPECT_FALSE(PrepareBridgeFrames(frames, Names({0, 4}), tmp / "ws", 1).has_value());
  fs::remove(frames / "selection.json");
  EXPECT_FALSE(PrepareBridgeFrames(frames, Names({0, 4}), tmp / "ws", 1).has_value());
}

}  // namespace
}  // namespace plantnerf
