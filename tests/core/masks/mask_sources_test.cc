// The readers find masks in every place a user keeps them: a masks/ folder beside the images,
// transforms.json mask_path, ROMI mask filesets and the virtual scanner's background channel.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "core/io/dataset.h"
#include "core/io/mask_io.h"
#include "core/io/transforms_json.h"
#include "core/util/file.h"
#include "core/util/json.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {
namespace fs = std::filesystem;
using testing::TempDir;

void WriteMat(const fs::path& path, const cv::Mat& m) {
  fs::create_directories(path.parent_path());
  ASSERT_TRUE(cv::imwrite(path.string(), m)) << path;
}

// A two-frame transforms.json dataset of 8x6 images in dir/images.
void WriteTransforms(const fs::path& dir, const Json& extra_frame0 = Json::object()) {
  Json frames = Json::array();
  for (int i = 0; i < 2; ++i) {
    WriteMat(dir / fmt::format("images/{}.png", i), cv::Mat(6, 8, CV_8UC3, cv::Scalar(30, 120, 40)));
    Json f = {{"file_path", fmt::format("images/{}.png", i)},
              {"transform_matrix", {{1, 0, 0, 0.1 * i}, {0, 1, 0, 0}, {0, 0, 1, 3}, {0, 0, 0, 1}}}};
    if (i == 0) f.update(extra_frame0);
    frames.push_back(f);
  }
  WriteJsonFile(dir / "transforms.json",
                {{"fl_x", 7}, {"fl_y", 7}, {"cx", 4}, {"cy", 3}, {"w", 8}, {"h", 6}, {"frames", frames}});
}

TEST(MaskSources, MasksFolderBesideTheImages) {
  TempDir tmp;
  WriteTransforms(tmp.path());
  WriteMat(tmp / "masks/1.png", cv::Mat(6, 8, CV_8UC1, cv::Scalar(255)));
  const Dataset d = LoadDataset(tmp.path());
  EXPECT_TRUE(d.frames[0].mask_path.empty());
  EXPECT_EQ(d.frames[1].mask_path.filename(), "1.png");
  EXPECT_FALSE(d.frames[1].mask_marks_background);
}

TEST(MaskSources, NerfstudioMaskPathAndRoundTrip) {
  TempDir tmp;
  WriteTransforms(tmp.path(), {{"mask_path", "segm/zero.png"}});
  WriteMat(tmp / "segm/zero.png", cv::Mat(6, 8, CV_8UC1, cv::Scalar(255)));
  const Dataset d = LoadDataset(tmp.path());
  EXPECT_EQ(fs::absolute(d.frames[0].mask_path).lexically_normal(),
            fs::absolute(tmp / "segm/zero.png").lexically_normal());
  const Json j = TransformsJsonFromDataset(d, tmp.path());
  EXPECT_EQ(j["frames"][0]["mask_path"], "segm/zero.png");
  EXPECT_FALSE(j["frames"][1].contains("mask_path"));
  WriteTransforms(tmp.path(), {{"mask_path", 3}});
  EXPECT_THROW(LoadDataset(tmp.path()), UserError);
}

TEST(MaskSources, FindMaskFileNamingRules) {
  TempDir tmp;
  WriteMat(tmp / "a.jpg", cv::Mat(6, 8, CV_8UC1, cv::Scalar(255)));
  WriteMat(tmp / "b.jpg.png", cv::Mat(6, 8, CV_8UC1, cv::Scalar(255)));
  WriteMat(tmp / "c_mask.png", cv::Mat(6, 8, CV_8UC1, cv::Scalar(255)));
  EXPECT_EQ(FindMaskFile(tmp.path(), "a.png").filename(), "a.jpg");
  EXPECT_EQ(FindMaskFile(tmp.path(), "b.jpg").filename(), "b.jpg.png");
  EXPECT_EQ(FindMaskFile(tmp.path(), "c.png").filename(), "c_mask.png");
  EXPECT_TRUE(FindMaskFile(tmp.path(), "d.png").empty());
  EXPECT_TRUE(FindMaskFile(tmp / "missing", "a.png").empty());
}

TEST(MaskSources, LoadMaskFileValuesAndInversion) {
  TempDir tmp;
  cv::Mat m(6, 8, CV_16UC1, cv::Scalar(0));
  m.at<uint16_t>(2, 3) = 7;
  WriteMat(tmp / "m.png", m);
  const Mask plant = LoadMaskFile(tmp / "m.png");
  EXPECT_TRUE(plant.at(3, 2));
  EXPECT_NEAR(PlantFraction(plant), 1.0 / 48, 1e-12);
  // A soft background coverage: full coverage is background, anything less is plant.
  cv::Mat bg(6, 8, CV_8UC1, cv::Scalar(255));
  bg.at<uint8_t>(1, 1) = 0;
  bg.at<uint8_t>(4, 6) = 200;  // a partly covered edge pixel
  WriteMat(tmp / "bg.png", bg);
  const Mask inverted = LoadMaskFile(tmp / "bg.png", /*marks_background=*/true);
  EXPECT_TRUE(inverted.at(1, 1));
  EXPECT_TRUE(inverted.at(6, 4));
  EXPECT_FALSE(inverted.at(0, 0));
  EXPECT_NEAR(PlantFraction(inverted), 2.0 / 48, 1e-12);
  EXPECT_THROW(LoadMaskFile(tmp / "none.png"), UserError);
  fs::create_directories(tmp / "bad");
  WriteFileAtomic(tmp / "bad/x.png", "not a png");
  EXPECT_THROW(LoadMaskFile(tmp / "bad/x.png"), UserError);
}

// A copy of the committed plantdb ROMI fixture.
fs::path CopyRomi(const TempDir& tmp) {
  const fs::path src = fs::path(PLANTNERF_TEST_DATA_DIR) / "romi" / "plantdb";
  const fs::path dst = tmp / "scan";
  fs::copy(src, dst, fs::copy_options::recursive);
  return dst;
}

TEST(MaskSources, RomiMasksFileset) {
  TempDir tmp;
  const fs::path scan = CopyRomi(tmp);
  const std::string set_id = "Masks_1__0__1__0____channel____rgb_5619aa428d";
  WriteMat(scan / set_id / "00001_rgb.png", cv::Mat(6, 8, CV_8UC1, cv::Scalar(255)));
  WriteJsonFile(scan / "files.json",
                {{"filesets", {{{"id", set_id},
                                {"files", {{{"id", "00001_rgb"}, {"file", "00001_rgb.png"}}}}}}}});
  const Dataset d = LoadDataset(scan);
  ASSERT_GE(d.frames.size(), 2u);
  EXPECT_TRUE(d.frames[0].mask_path.empty());
  EXPECT_EQ(d.frames[1].mask_path, scan / set_id / "00001_rgb.png");
}

TEST(MaskSources, RomiVirtualBackgroundChannel) {
  TempDir tmp;
  const fs::path scan = CopyRomi(tmp);
  Json meta = ReadJsonFile(scan / "metadata/images/00002_rgb.json");
  meta["channel"] = "background";
  WriteJsonFile(scan / "metadata/images/00002_background.json", meta);
  WriteMat(scan / "images/00002_background.png", cv::Mat(6, 8, CV_8UC1, cv::Scalar(255)));
  const Dataset d = LoadDataset(scan);
  ASSERT_EQ(d.frames.size(), 4u);  // the background view is not a frame
  EXPECT_EQ(d.frames[2].mask_path.filename(), "00002_background.png");
  EXPECT_TRUE(d.frames[2].mask_marks_background);
  EXPECT_TRUE(d.frames[1].mask_path.empty());
}

}  // namespace
}  // namespace plantnerf
