#include "core/masks/segmentation.h"

#include <gtest/gtest.h>

#include "core/util/rng.h"
#include "tests/core/masks/synthetic_plant.h"
#include "tests/testing.h"

namespace plantnerf::masks {
namespace {

using testing::MakeSyntheticPlant;

TEST(MaskOptions, DefaultsAreValidAndRoundTrip) {
  MaskOptions o;
  std::string error;
  EXPECT_TRUE(o.IsValid(&error)) << error;
  o.segmentation = "given";
  o.masks_dir = "/tmp/m";
  o.min_plant_fraction = 0.01;
  MaskOptions back;
  back.UpdateFromJson(o.ToJson(), "test");
  EXPECT_EQ(back.ToJson(), o.ToJson());
}

TEST(MaskOptions, RejectsBadValues) {
  MaskOptions o;
  o.segmentation = "maybe";
  std::string error;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("segmentation"), std::string::npos) << error;
  o = MaskOptions();
  o.min_plant_fraction = 0.5;
  o.max_plant_fraction = 0.4;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_THROW(o.UpdateFromJson(Json{{"no_such_option", 1}}, "test"), UserError);
}

TEST(Otsu, SplitsTwoClusters) {
  Rng rng(testing::kTestSeed);
  std::vector<float> v;
  for (int i = 0; i < 3000; ++i) v.push_back(0.1f + 0.05f * rng.Uniform());
  for (int i = 0; i < 1000; ++i) v.push_back(0.8f + 0.05f * rng.Uniform());
  const OtsuResult r = OtsuThreshold(v);
  ASSERT_TRUE(r.ok);
  EXPECT_GT(r.threshold, 0.15);
  EXPECT_LT(r.threshold, 0.8);
  EXPECT_NEAR(r.mean_below, 0.125, 0.01);
  EXPECT_NEAR(r.mean_above, 0.825, 0.01);
  EXPECT_GT(r.separability, 0.95);
  EXPECT_FALSE(OtsuThreshold(std::vector<float>(10, 1.0f)).ok);
}

// Paints random non-green rectangles (a cluttered room) on the background of `plant`.
void Clutter(testing::SyntheticPlant* plant, uint64_t seed) {
  Rng rng(seed);
  cv::Mat room = plant->bgr.clone();
  for (int i = 0; i < 40; ++i) {
    const int x = static_cast<int>(rng.Uniform() * room.cols), y = static_cast<int>(rng.Uniform() * room.rows);
    const cv::Rect r(x, y, 10 + static_cast<int>(60 * rng.Uniform()), 10 + static_cast<int>(60 * rng.Uniform()));
    const double grey = 40 + 180 * rng.Uniform();
    const cv::Scalar colour(grey * (0.6 + 0.6 * rng.Uniform()), grey * (0.5 + 0.3 * rng.Uniform()),
                            grey * (0.6 + 0.6 * rng.Uniform()));  // never greener than red and blue
    cv::rectangle(room, r, colour, cv::FILLED);
  }
  for (int y = 0; y < room.rows; ++y) {
    for (int x = 0; x < room.cols; ++x) {
      if (!plant->truth.at(x, y)) plant->bgr.at<cv::Vec3b>(y, x) = room.at<cv::Vec3b>(y, x);
    }
  }
}

TEST(Segmentation, ExgFindsAGreenPlant) {
  MaskOptions o;
  o.method = "exg";
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    const auto plant = MakeSyntheticPlant(320, 240, cv::Scalar(40, 150, 60),
                                          cv::Scalar(90, 110, 130), seed);
    const SegmentationResult r = SegmentImage(plant.bgr, o);
    EXPECT_EQ(r.method, "exg") << r.note;
    const double iou = MaskIoU(r.mask, plant.truth);
    EXPECT_GE(iou, 0.9) << "seed " << seed;
    EXPECT_NEAR(r.plant_fraction, PlantFraction(plant.truth), 0.02);
  }
}

TEST(Segmentation, BestTakesTheBorderModelOnAPlainBackdropAndExgInAClutteredRoom) {
  auto plant = MakeSyntheticPlant(320, 240, cv::Scalar(40, 150, 60), cv::Scalar(90, 110, 130), 8);
  const SegmentationResult plain = SegmentImage(plant.bgr, MaskOptions());
  EXPECT_EQ(plain.method, "border") << plain.note;
  EXPECT_NE(plain.note.find("plain border"), std::string::npos) << plain.note;
  EXPECT_GE(MaskIoU(plain.mask, plant.truth), 0.9);
  Clutter(&plant, 9);
  const SegmentationResult room = SegmentImage(plant.bgr, MaskOptions());
  EXPECT_EQ(room.method, "exg") << room.note;
  EXPECT_GE(MaskIoU(room.mask, plant.truth), 0.9);
  MaskOptions border;
  border.method = "border";
  EXPECT_LT(MaskIoU(SegmentImage(plant.bgr, border).mask, plant.truth), 0.9)
      << "the border model alone is worse in clutter (why best prefers ExG there)";
}

TEST(Segmentation, ExgExrFindsAGreenPlant) {
  const auto plant = MakeSyntheticPlant(320, 240, cv::Scalar(40, 150, 60),
                                        cv::Scalar(90, 110, 130), 7);
  MaskOptions o;
  o.method = "exg_exr";
  const SegmentationResult r = SegmentImage(plant.bgr, o);
  EXPECT_EQ(r.method, "exg_exr");
  EXPECT_GE(MaskIoU(r.mask, plant.truth), 0.9);
}

TEST(Segmentation, BorderModelFindsAPurplePlant) {
  // A purple plant on a grey backdrop: the colour index sees no green, the border model does.
  const auto plant = MakeSyntheticPlant(320, 240, cv::Scalar(140, 40, 150),
                                        cv::Scalar(120, 120, 120), 4);
  const SegmentationResult r = SegmentImage(plant.bgr, MaskOptions());
  EXPECT_EQ(r.method, "border") << r.note;
  EXPECT_GE(MaskIoU(r.mask, plant.truth), 0.9);
  // Without the plain-backdrop rule the colour index is tried first, finds no plausible plant
  // and the border model is the fallback.
  MaskOptions o;
  o.plain_border_level = 0;
  const SegmentationResult fallback = SegmentImage(plant.bgr, o);
  EXPECT_EQ(fallback.method, "border");
  EXPECT_NE(fallback.note.find("exg"), std::string::npos) << "why the colour index was not taken";
  EXPECT_GE(MaskIoU(fallback.mask, plant.truth), 0.9);
}

TEST(Segmentation, NoPlantInAnEmptyRoom) {
  const auto empty = MakeSyntheticPlant(200, 150, cv::Scalar(0, 0, 0), cv::Scalar(110, 115, 120),
                                        5, 12.0, /*leaves=*/0);
  cv::Mat room = empty.bgr.clone();  // no leaves; the stem line is removed by repainting it
  cv::line(room, cv::Point(100, 149), cv::Point(100, 75), cv::Scalar(110, 115, 120), 3);
  const SegmentationResult r = SegmentImage(room, MaskOptions());
  EXPECT_EQ(r.method, "none") << r.note;
  EXPECT_EQ(PlantFraction(r.mask), 0.0);
  EXPECT_FALSE(r.note.empty());
}

TEST(Segmentation, CleanUpDropsSpecksAndKeepsTheBlob) {
  Mask m(100, 100);
  for (int y = 30; y < 70; ++y) {
    for (int x = 30; x < 70; ++x) m.pixels[y * 100 + x] = 255;
  }
  m.pixels[5 * 100 + 5] = 255;  // a speck
  m.pixels[50 * 100 + 50] = 0;  // a pinhole
  CleanUpMask(&m, 1, 0.001);
  EXPECT_FALSE(m.at(5, 5));
  EXPECT_TRUE(m.at(50, 50));
  EXPECT_NEAR(PlantFraction(m), 0.16, 0.005);
}

// A pale stem (its index diluted by the backdrop) joined to a green leaf is plant with the
// hysteresis and not without; a pale patch that touches no plant stays background.
TEST(Segmentation, HysteresisKeepsAPaleStemJoinedToThePlant) {
  cv::Mat img(200, 200, CV_8UC3, cv::Scalar(100, 100, 100));                      // grey, BGR
  img(cv::Rect(80, 120, 40, 40)).setTo(cv::Scalar(40, 200, 40));                  // leaf
  img(cv::Rect(99, 40, 2, 80)).setTo(cv::Scalar(80, 140, 100));                   // pale stem
  img(cv::Rect(20, 20, 10, 10)).setTo(cv::Scalar(80, 140, 100));                  // pale patch
  MaskOptions o;
  o.method = "exg";
  const SegmentationResult plain = SegmentImage(img, o);
  ASSERT_EQ(plain.method, "exg") << plain.note;
  EXPECT_TRUE(plain.mask.at(100, 140));
  EXPECT_FALSE(plain.mask.at(100, 60));
  o.hysteresis = 0.7;
  const SegmentationResult grown = SegmentImage(img, o);
  EXPECT_TRUE(grown.mask.at(100, 140));
  EXPECT_TRUE(grown.mask.at(99, 60));
  EXPECT_TRUE(grown.mask.at(100, 41));
  EXPECT_FALSE(grown.mask.at(25, 25));
  EXPECT_FALSE(grown.mask.at(60, 60));
  o.hysteresis = 1.0;
  EXPECT_FALSE(o.IsValid());
}

TEST(Segmentation, DarkPixelsAreBackgroundForTheColourIndex) {
  cv::Mat img(10, 10, CV_8UC3, cv::Scalar(1, 3, 1));  // almost black, greenish by ratio
  const std::vector<float> v = ColourIndex(img, "exg", 0.04);
  for (float x : v) EXPECT_TRUE(std::isnan(x));
}

}  // namespace
}  // namespace plantnerf::masks
