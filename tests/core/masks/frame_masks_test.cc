// ComputeMasks / WriteMaskSet: given masks, alpha, automatic segmentation, and every bad input
// (wrong size, empty, all plant, some frames only, "given" without masks, no plant anywhere).
#include "core/masks/frame_masks.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "core/util/json.h"
#include "core/util/logging.h"
#include "tests/core/masks/synthetic_plant.h"
#include "tests/testing.h"

namespace plantnerf::masks {
namespace {
namespace fs = std::filesystem;
using testing::MakeSyntheticPlant;
using testing::TempDir;

void WriteMat(const fs::path& path, const cv::Mat& m) {
  fs::create_directories(path.parent_path());
  ASSERT_TRUE(cv::imwrite(path.string(), m)) << path;
}

cv::Mat MaskMat(const Mask& m) {
  return cv::Mat(m.height, m.width, CV_8UC1, const_cast<uint8_t*>(m.pixels.data())).clone();
}

// `n` green synthetic plants in dir/images/NNNNN.png; truth masks returned.
Dataset MakeFrames(const fs::path& dir, int n, std::vector<Mask>* truth) {
  Dataset d;
  d.source_format = "transforms.json";
  d.root = dir;
  for (int i = 0; i < n; ++i) {
    const auto plant = MakeSyntheticPlant(160, 120, cv::Scalar(40, 150, 60),
                                          cv::Scalar(90, 110, 130), 100 + i);
    DatasetFrame f;
    f.name = fmt::format("images/{:05d}.png", i);
    f.image_path = dir / f.name;
    WriteMat(f.image_path, plant.bgr);
    d.frames.push_back(f);
    if (truth != nullptr) truth->push_back(plant.truth);
  }
  return d;
}

// Captures warnings while alive.
struct WarningLog {
  std::vector<std::string> lines;
  LogSink previous;
  WarningLog() {
    previous = SetLogSink([this](LogLevel level, const std::string& m) {
      if (level == LogLevel::kWarning) lines.push_back(m);
    });
  }
  ~WarningLog() { SetLogSink(previous); }
  bool Has(const std::string& s) const {
    for (const auto& l : lines) {
      if (l.find(s) != std::string::npos) return true;
    }
    return false;
  }
};

TEST(FrameMasks, AutoSegmentsFramesWithoutMasks) {
  TempDir tmp;
  std::vector<Mask> truth;
  const Dataset d = MakeFrames(tmp.path(), 3, &truth);
  const MaskSet set = ComputeMasks(d, MaskOptions(), {}, 1);
  ASSERT_EQ(set.masks.size(), 3u);
  EXPECT_EQ(set.summary.source, "auto");
  EXPECT_EQ(set.summary.num_auto, 3);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(set.summary.frames[i].method, "border");  // a plain backdrop
    EXPECT_GE(MaskIoU(set.masks[i], truth[i]), 0.9);
  }
  EXPECT_TRUE(set.summary.warnings.empty());
}

TEST(FrameMasks, GivenMasksAreUsedAsTheyAre) {
  TempDir tmp;
  std::vector<Mask> truth;
  Dataset d = MakeFrames(tmp.path(), 2, &truth);
  for (size_t i = 0; i < 2; ++i) {
    d.frames[i].mask_path = tmp / fmt::format("masks/{:05d}.png", i);
    WriteMat(d.frames[i].mask_path, MaskMat(truth[i]) / 255);  // values 0/1: non-zero = plant
  }
  const MaskSet set = ComputeMasks(d, MaskOptions(), {}, 1);
  EXPECT_EQ(set.summary.source, "given");
  EXPECT_EQ(set.summary.num_given, 2);
  EXPECT_DOUBLE_EQ(MaskIoU(set.masks[0], truth[0]), 1.0);
}

TEST(FrameMasks, NerfstudioMaskPathOutsideTheMasksFolder) {
  TempDir tmp;
  std::vector<Mask> truth;
  Dataset d = MakeFrames(tmp.path(), 1, &truth);
  d.frames[0].mask_path = tmp / "elsewhere/m0.png";
  WriteMat(d.frames[0].mask_path, MaskMat(truth[0]));
  EXPECT_EQ(ComputeMasks(d, MaskOptions(), {}, 1).summary.frames[0].source, "nerfstudio");
}

TEST(FrameMasks, AlphaChannelGivesTheMask) {
  TempDir tmp;
  std::vector<Mask> truth;
  Dataset d = MakeFrames(tmp.path(), 1, &truth);
  cv::Mat bgr = cv::imread(d.frames[0].image_path.string()), bgra;
  cv::cvtColor(bgr, bgra, cv::COLOR_BGR2BGRA);
  cv::Mat alpha = MaskMat(truth[0]);
  cv::insertChannel(alpha, bgra, 3);
  WriteMat(d.frames[0].image_path, bgra);
  const MaskSet set = ComputeMasks(d, MaskOptions(), {}, 1);
  EXPECT_EQ(set.summary.frames[0].source, "alpha");
  EXPECT_DOUBLE_EQ(MaskIoU(set.masks[0], truth[0]), 1.0);
}

TEST(FrameMasks, WrongSizeNamesBothSizesAndWritesNothing) {
  TempDir tmp;
  Dataset d = MakeFrames(tmp.path(), 2, nullptr);
  d.frames[1].mask_path = tmp / "masks/00001.png";
  WriteMat(d.frames[1].mask_path, cv::Mat(60, 80, CV_8UC1, cv::Scalar(255)));
  try {
    ComputeMasks(d, MaskOptions(), {}, 1);
    FAIL() << "no error";
  } catch (const UserError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("00001.png"), std::string::npos) << m;
    EXPECT_NE(m.find("80x60"), std::string::npos) << m;
    EXPECT_NE(m.find("160x120"), std::string::npos) << m;
  }
}

TEST(FrameMasks, EmptyAndAllPlantMasksFallBackToAuto) {
  TempDir tmp;
  std::vector<Mask> truth;
  Dataset d = MakeFrames(tmp.path(), 2, &truth);
  d.frames[0].mask_path = tmp / "masks/00000.png";
  WriteMat(d.frames[0].mask_path, cv::Mat(120, 160, CV_8UC1, cv::Scalar(0)));
  d.frames[1].mask_path = tmp / "masks/00001.png";
  WriteMat(d.frames[1].mask_path, cv::Mat(120, 160, CV_8UC1, cv::Scalar(255)));
  WarningLog log;
  const MaskSet set = ComputeMasks(d, MaskOptions(), {}, 1);
  EXPECT_TRUE(log.Has("00000.png: empty mask")) << fmt::format("{}", fmt::join(log.lines, "\n"));
  EXPECT_TRUE(log.Has("00001.png: the mask is all plant"));
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(set.summary.frames[i].source, "auto");
    EXPECT_GE(MaskIoU(set.masks[i], truth[i]), 0.9);
  }
}

TEST(FrameMasks, SomeFramesOnlyWarnsWithTheCount) {
  TempDir tmp;
  std::vector<Mask> truth;
  Dataset d = MakeFrames(tmp.path(), 3, &truth);
  d.frames[0].mask_path = tmp / "masks/00000.png";
  WriteMat(d.frames[0].mask_path, MaskMat(truth[0]));
  WarningLog log;
  const MaskSet set = ComputeMasks(d, MaskOptions(), {}, 1);
  EXPECT_TRUE(log.Has("masks were given for 1 of 3 frames only; the other 2 are segmented"));
  EXPECT_EQ(set.summary.source, "mixed");
  EXPECT_EQ(set.summary.num_given, 1);
  EXPECT_EQ(set.summary.num_auto, 2);
}

TEST(FrameMasks, GivenWithoutMasksIsAnError) {
  TempDir tmp;
  const Dataset d = MakeFrames(tmp.path(), 1, nullptr);
  MaskOptions o;
  o.segmentation = "given";
  EXPECT_THROW(ComputeMasks(d, o, {}, 1), UserError);
  o.segmentation = "none";
  const MaskSet none = ComputeMasks(d, o, {}, 1);
  EXPECT_EQ(none.summary.source, "none");
  EXPECT_TRUE(none.masks[0].empty());
}

TEST(FrameMasks, MasksDirOverridesAndMustMatch) {
  TempDir tmp;
  std::vector<Mask> truth;
  const Dataset d = MakeFrames(tmp.path(), 2, &truth);
  MaskOptions o;
  o.masks_dir = tmp / "user_masks";
  WriteMat(o.masks_dir / "00001_mask.png", MaskMat(truth[1]));
  const MaskSet set = ComputeMasks(d, o, {}, 1);
  EXPECT_EQ(set.summary.frames[1].source, "given");
  EXPECT_EQ(set.summary.frames[0].source, "auto");
  fs::remove(o.masks_dir / "00001_mask.png");
  WriteMat(o.masks_dir / "other.png", MaskMat(truth[1]));
  EXPECT_THROW(ComputeMasks(d, o, {}, 1), UserError);
}

TEST(FrameMasks, NoPlantAnywhereFallsBackToNoMasks) {
  TempDir tmp;
  Dataset d;
  for (int i = 0; i < 2; ++i) {
    cv::Mat room(120, 160, CV_8UC3, cv::Scalar(110, 115, 120));
    cv::randn(room, cv::Scalar(110, 115, 120), cv::Scalar(4, 4, 4));
    DatasetFrame f;
    f.name = fmt::format("{}.png", i);
    f.image_path = tmp / f.name;
    WriteMat(f.image_path, room);
    d.frames.push_back(f);
  }
  WarningLog log;
  const MaskSet set = ComputeMasks(d, MaskOptions(), {}, 1);
  EXPECT_TRUE(log.Has("no plant found"));
  EXPECT_EQ(set.summary.source, "none");
  EXPECT_EQ(set.summary.num_none, 2);
  for (const Mask& m : set.masks) EXPECT_TRUE(m.empty());
}

TEST(FrameMasks, WriteMaskSetWritesPngsAndIndexAndKeepsUserFiles) {
  TempDir tmp;
  const Dataset d = MakeFrames(tmp.path(), 2, nullptr);
  const fs::path dir = tmp / "project/masks";
  const MaskFileFn file = [&](const std::string& stem) { return dir / (stem + ".png"); };
  WriteMat(dir / "users_own.png", cv::Mat(4, 4, CV_8UC1, cv::Scalar(1)));
  MaskSet set = ComputeMasks(d, MaskOptions(), {}, 1);
  WriteMaskSet(set, file, dir / "masks.json");
  const Mask back = LoadMaskFile(dir / "00000.png");
  EXPECT_DOUBLE_EQ(MaskIoU(back, set.masks[0]), 1.0);
  const cv::Mat raw = cv::imread((dir / "00000.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(raw.type(), CV_8UC1);
  double lo, hi;
  cv::minMaxLoc(raw, &lo, &hi);
  EXPECT_EQ(hi, 255);
  const Json index = ReadJsonFile(dir / "masks.json");
  EXPECT_EQ(index["source"], "auto");
  EXPECT_EQ(index["frames"].size(), 2u);
  EXPECT_GT(index["frames"][0]["plant_fraction"].get<double>(), 0.01);
  // The earlier automatic masks are ours: not given, and deleted when no longer masks.
  EXPECT_EQ(OwnMaskFiles(dir / "masks.json", file).size(), 2u);
  MaskOptions none;
  none.segmentation = "none";
  WriteMaskSet(ComputeMasks(d, none, {}, 1), file, dir / "masks.json");
  EXPECT_FALSE(fs::exists(dir / "00000.png"));
  EXPECT_TRUE(fs::exists(dir / "users_own.png"));
  EXPECT_TRUE(fs::exists(dir / "masks.json"));
}

}  // namespace
}  // namespace plantnerf::masks
