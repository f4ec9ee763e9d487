// The training stage's background: the images' border colour when neither the user nor the
// preset sets one (a grey backdrop trains against grey, not the old black default), the user's
// --background when given, and the preset's when it has one.
#include <gtest/gtest.h>

#include <cmath>

#include "core/io/image.h"
#include "core/io/mask_io.h"
#include "core/io/transforms_json.h"
#include "core/pipeline/train_stage.h"
#include "core/train/view_metrics.h"
#include "core/util/file.h"
#include "tests/core/train/synthetic_scene.h"
#include "tests/testing.h"

namespace plantnerf::pipeline {
namespace {
namespace fs = std::filesystem;

// A transforms.json dataset of sphere views on a grey (0.5) backdrop; with `masks`, masks/ beside
// images/ marks the sphere pixels.
fs::path GreyDataset(const fs::path& dir, bool masks = false) {
  Dataset dataset;
  int v = 0;
  for (model::ViewInput& view : train::scene::MakeSphereViews(8, 32)) {
    Image& im = view.image;
    for (int row = 0; row < im.height; ++row) {
      for (int col = 0; col < im.width; ++col) {
        if (im.at(col, row, 0) + im.at(col, row, 1) + im.at(col, row, 2) > 0) continue;
        for (int c = 0; c < 3; ++c) im.at(col, row, c) = 0.5f;
      }
    }
    const std::string name = fmt::format("view_{:02d}", v++);
    if (masks) {
      Mask mask(im.width, im.height);
      for (int row = 0; row < im.height; ++row) {
        for (int col = 0; col < im.width; ++col) {
          if (im.at(col, row, 0) != 0.5f) mask.pixels[static_cast<size_t>(row) * im.width + col] = 255;
        }
      }
      SaveMaskPng(dir / "masks" / (name + ".png"), mask);
    }
    SaveImage(dir / "images" / (name + ".png"), im);
    if (dataset.cameras.empty()) dataset.cameras.push_back(view.camera);
    dataset.frames.push_back({name, dir / "images" / (name + ".png"), 0, view.cam_from_world});
  }
  dataset.bounds = train::scene::SphereBounds();
  WriteTransformsJson(dataset, dir / "transforms.json");
  return dir;
}

std::vector<double> TrainingBackground(const fs::path& dataset, const TrainStageOptions& base,
                                       const fs::path& project) {
  TrainStageOptions options = base;
  options.input = dataset;
  const PreparedTraining prepared = PrepareTraining(project, options, 1);
  return prepared.config.at("training").at("background").get<std::vector<double>>();
}

TEST(TrainBackground, TheImagesBorderColourWhenNoneIsSet) {
  testing::TempDir dir;
  const fs::path data = GreyDataset(dir / "grey");
  const std::vector<double> auto_bg = TrainingBackground(data, {}, dir / "p1");
  ASSERT_EQ(auto_bg.size(), 3u);
  for (double c : auto_bg) EXPECT_NEAR(c, 0.5, 1.0 / 255);

  TrainStageOptions white;
  white.background = {1, 1, 1};
  EXPECT_EQ(TrainingBackground(data, white, dir / "p2"), (std::vector<double>{1, 1, 1}));

  // A preset that sets a background keeps it.
  WriteFileAtomic(dir / "black.json", R"({"parent": "fast", "training": {"background": [0, 0, 0]}})");
  TrainStageOptions preset;
  preset.preset = (dir / "black.json").string();
  EXPECT_EQ(TrainingBackground(data, preset, dir / "p3"), (std::vector<double>{0, 0, 0}));
}

TEST(TrainMasks, MasksBesideTheImagesReachTheTrainingViewsAtTheirResolution) {
  testing::TempDir dir;
  const fs::path data = GreyDataset(dir / "grey", /*masks=*/true);
  TrainStageOptions options;
  options.input = data;
  options.downscale = 2;
  const PreparedTraining prepared = PrepareTraining(dir / "p", options, 1);
  int64_t with_masks = 0, plant = 0;
  for (const model::TrainingView& v : prepared.data->views()) {
    if (v.mask.empty()) continue;
    ++with_masks;
    ASSERT_EQ(v.mask.size(), static_cast<size_t>(v.camera.width) * v.camera.height);
    for (size_t p = 0; p < v.mask.size(); ++p) {
      plant += v.mask[p];
      // A plant block holds sphere colour: its image value is not the backdrop's grey.
      if (v.mask[p]) continue;
      EXPECT_NEAR(v.rgb[3 * p] / 65535.0, 128.0 / 255, 1e-3) << "background block " << p;
    }
  }
  EXPECT_EQ(with_masks, static_cast<int64_t>(prepared.data->views().size()));
  EXPECT_GT(plant, 0);
}

TEST(TrainMasks, PlantPsnrPoolsEveryPlantPixelOnce) {
  train::ViewMetrics a, b, none;
  a.plant_pixels = 100;
  a.psnr_plant = 20.0;  // MSE 0.01
  b.plant_pixels = 300;
  b.psnr_plant = 30.0;  // MSE 0.001
  none.psnr = 40.0;     // no mask: left out
  const double pooled = train::PooledPlantPsnr({a, b, none});
  EXPECT_NEAR(pooled, -10.0 * std::log10((100 * 0.01 + 300 * 0.001) / 400.0), 1e-9);
  EXPECT_TRUE(std::isnan(train::PooledPlantPsnr({none})));
}

}  // namespace
}  // namespace plantnerf::pipeline
