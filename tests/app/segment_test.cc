// `plantnerf segment`: masks and masks.json from a dataset, the flags from MaskOptions' table,
// and bad input (a mask of the wrong size, --segmentation given without masks) leaving no index.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "core/io/mask_io.h"
#include "core/util/json.h"
#include "tests/core/masks/synthetic_plant.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {
namespace fs = std::filesystem;
using testing::RunPlantnerf;
using testing::TempDir;

// A three-frame transforms.json dataset of green synthetic plants in `dir`.
void WriteDataset(const fs::path& dir) {
  Json frames = Json::array();
  for (int i = 0; i < 3; ++i) {
    const auto plant = testing::MakeSyntheticPlant(160, 120, cv::Scalar(40, 150, 60),
                                                   cv::Scalar(90, 110, 130), 40 + i);
    fs::create_directories(dir / "images");
    cv::imwrite((dir / fmt::format("images/{:05d}.png", i)).string(), plant.bgr);
    frames.push_back({{"file_path", fmt::format("images/{:05d}.png", i)},
                      {"transform_matrix", {{1, 0, 0, 0.2 * i}, {0, 1, 0, 0}, {0, 0, 1, 3}, {0, 0, 0, 1}}}});
  }
  WriteJsonFile(dir / "transforms.json", {{"fl_x", 150}, {"fl_y", 150}, {"cx", 80}, {"cy", 60},
                                          {"w", 160}, {"h", 120}, {"frames", frames}});
}

TEST(Segment, WritesMasksAndIndex) {
  TempDir tmp;
  WriteDataset(tmp / "data");
  const auto r = RunPlantnerf(fmt::format("segment {} -o {} --json", (tmp / "data").string(),
                                          (tmp / "P").string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json index = ReadJsonFile(tmp / "P/masks/masks.json");
  EXPECT_EQ(index["source"], "auto");
  EXPECT_EQ(index["num_auto"], 3);
  for (int i = 0; i < 3; ++i) {
    const Mask m = LoadMaskFile(tmp / fmt::format("P/masks/{:05d}.png", i));
    EXPECT_GT(PlantFraction(m), 0.02);
    EXPECT_LT(PlantFraction(m), 0.5);
  }
  // Run again with no masks: the automatic masks are deleted, the index says none.
  const auto none = RunPlantnerf(fmt::format("segment {} -o {} --segmentation none",
                                             (tmp / "data").string(), (tmp / "P").string()));
  ASSERT_EQ(none.exit_code, 0) << none.output;
  EXPECT_FALSE(fs::exists(tmp / "P/masks/00000.png"));
  EXPECT_EQ(ReadJsonFile(tmp / "P/masks/masks.json")["source"], "none");
}

TEST(Segment, BadInputIsAClearErrorAndWritesNoIndex) {
  TempDir tmp;
  WriteDataset(tmp / "data");
  const auto given = RunPlantnerf(fmt::format("segment {} -o {} --segmentation given",
                                              (tmp / "data").string(), (tmp / "P").string()));
  EXPECT_EQ(given.exit_code, 1) << given.output;
  EXPECT_NE(given.output.find("no frame has a mask"), std::string::npos) << given.output;
  fs::create_directories(tmp / "data/masks");
  cv::imwrite((tmp / "data/masks/00001.png").string(), cv::Mat(60, 80, CV_8UC1, cv::Scalar(255)));
  const auto size = RunPlantnerf(fmt::format("segment {} -o {}", (tmp / "data").string(),
                                             (tmp / "P").string()));
  EXPECT_EQ(size.exit_code, 1) << size.output;
  EXPECT_NE(size.output.find("80x60"), std::string::npos) << size.output;
  EXPECT_NE(size.output.find("160x120"), std::string::npos) << size.output;
  EXPECT_FALSE(fs::exists(tmp / "P/masks/masks.json"));
  const auto bad_flag = RunPlantnerf(fmt::format("segment {} --segmentation maybe",
                                                 (tmp / "data").string()));
  EXPECT_NE(bad_flag.exit_code, 0);
  EXPECT_NE(bad_flag.output.find("--segmentation"), std::string::npos) << bad_flag.output;
}

TEST(Segment, TheMasksFolderBesideTheImagesIsGiven) {
  TempDir tmp;
  WriteDataset(tmp / "data");
  fs::create_directories(tmp / "data/masks");
  cv::Mat m(120, 160, CV_8UC1, cv::Scalar(0));
  cv::rectangle(m, cv::Rect(40, 30, 50, 40), cv::Scalar(1), cv::FILLED);
  for (int i = 0; i < 3; ++i) cv::imwrite((tmp / fmt::format("data/masks/{:05d}.png", i)).string(), m);
  // -o omitted: the project is the dataset's folder; its given masks stay as they are.
  const auto r = RunPlantnerf(fmt::format("segment {}", (tmp / "data").string()));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Json index = ReadJsonFile(tmp / "data/masks/masks.json");
  EXPECT_EQ(index["source"], "given");
  const cv::Mat back = cv::imread((tmp / "data/masks/00000.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(back.at<uint8_t>(50, 60), 1);  // not rewritten
}

}  // namespace
}  // namespace plantnerf
