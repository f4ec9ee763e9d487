// The training stage's background: the images' border colour when neither the user nor the
// preset sets one (a grey backdrop trains against grey, not the old black default), the user's
// --background when given, and the preset's when it has one.
#include <gtest/gtest.h>

#include "core/io/image.h"
#include "core/io/transforms_json.h"
#include "core/pipeline/train_stage.h"
#include "core/util/file.h"
#include "tests/core/train/synthetic_scene.h"
#include "tests/testing.h"

namespace plantnerf::pipeline {
namespace {
namespace fs = std::filesystem;

// A transforms.json dataset of sphere views on a grey (0.5) backdrop.
fs::path GreyDataset(const fs::path& dir) {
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

}  // namespace
}  // namespace plantnerf::pipeline
