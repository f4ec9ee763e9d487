// WriteUncertaintyMaps on a tiny analytic scene with an untrained dropout field: every file of
// the maps folder, float maps that read back with U_total = U_ep + U_al, the residual file with
// one ray per held-out pixel, and bad input (no views, a view out of range, K < 2).
#include <gtest/gtest.h>

#include <filesystem>

#include "core/conformal/residual_file.h"
#include "core/io/image.h"
#include "core/uncertainty/maps.h"
#include "core/util/check.h"
#include "tests/core/train/synthetic_scene.h"
#include "tests/testing.h"

namespace plantnerf::uncertainty {
namespace {

struct Scene {
  model::TrainingData data;
  model::LoadedModel model;
};

Scene MakeScene() {
  model::TrainingDataOptions options;
  options.holdout_every = 2;  // views 0 and 2 held out
  Scene s{model::TrainingData::FromImages(train::scene::MakeSphereViews(4, 12),
                                          train::scene::SphereBounds(), options),
          {}};
  const Json field = {{"otype", "HashGridField"},
                      {"dropout", 0.2},
                      {"encoding", {{"n_levels", 4}, {"log2_hashmap_size", 12}, {"max_resolution", 32}}},
                      {"trunk", {{"n_neurons", 16}}},
                      {"color_mlp", {{"n_neurons", 16}}}};
  s.model.config = Json{{"field", field}};
  s.model.field = MakeField(field, testing::kTestSeed);
  s.model.box = s.data.scene_box();
  s.model.sampling.march.step_size = 1.7320508f / 64.0f;
  return s;
}

TEST(UncertaintyMaps, DefaultOptionsValid) {
  MapsOptions o;
  std::string error;
  EXPECT_TRUE(o.IsValid(&error)) << error;
}

TEST(UncertaintyMaps, WritesFloatMapsHeatmapsAndResiduals) {
  const Scene s = MakeScene();
  testing::TempDir dir;
  const std::filesystem::path maps = dir.path() / "maps";
  MapsOptions options;
  options.mc.passes = 4;
  const MapsSummary summary = WriteUncertaintyMaps(s.model, s.data, {0, 1, 2}, maps, options);
  ASSERT_EQ(summary.views.size(), 3u);
  EXPECT_TRUE(summary.shared_encoding);
  for (const ViewMapsSummary& v : summary.views) {
    for (const char* suffix : {"_rgb.tiff", "_rgb.png", "_u_al.tiff", "_u_ep.tiff", "_u_total.tiff",
                               "_depth.tiff", "_opacity.tiff", "_u_al.png", "_u_ep.png",
                               "_u_total.png", "_depth.png"}) {
      EXPECT_TRUE(std::filesystem::exists(maps / (v.stem + suffix))) << v.stem << suffix;
    }
    const Image al = LoadImage(maps / (v.stem + "_u_al.tiff"));
    const Image ep = LoadImage(maps / (v.stem + "_u_ep.tiff"));
    const Image total = LoadImage(maps / (v.stem + "_u_total.tiff"));
    ASSERT_EQ(total.width, 12);
    ASSERT_EQ(total.channels, 1);
    double max_ep = 0;
    for (size_t i = 0; i < total.pixels.size(); ++i) {
      EXPECT_EQ(total.pixels[i], al.pixels[i] + ep.pixels[i]);
      max_ep = std::max<double>(max_ep, ep.pixels[i]);
    }
    EXPECT_GT(max_ep, 0.0);
    EXPECT_TRUE(std::isfinite(v.psnr));
  }
  EXPECT_TRUE(std::filesystem::exists(maps / "uncertainty.json"));
  // Residuals: the two held-out views (0 and 2), every pixel; view 1 is a training view.
  EXPECT_EQ(summary.residual_rays, 2 * 12 * 12);
  const conformal::PlantResiduals r = conformal::ReadResidualFile(maps / "residuals.bin", "plant");
  EXPECT_EQ(r.size(), 2u * 12 * 12);
  // The views have no plant masks: no plant flags (the file stays version 1), said in the summary.
  const conformal::ResidualFileData d = conformal::ReadResidualFileData(maps / "residuals.bin", "p");
  EXPECT_EQ(d.version, 1u);
  EXPECT_TRUE(d.plant.empty());
  EXPECT_EQ(summary.residual_plant_rays, -1);
  EXPECT_NE(summary.message.find("no plant flags"), std::string::npos) << summary.message;
}

TEST(UncertaintyMaps, BadInputIsAUserError) {
  const Scene s = MakeScene();
  testing::TempDir dir;
  MapsOptions options;
  EXPECT_THROW(WriteUncertaintyMaps(s.model, s.data, {}, dir.path(), options), UserError);
  EXPECT_THROW(WriteUncertaintyMaps(s.model, s.data, {4}, dir.path(), options), UserError);
  options.mc.passes = 1;
  EXPECT_THROW(WriteUncertaintyMaps(s.model, s.data, {0}, dir.path(), options), UserError);
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "uncertainty.json"));
}

TEST(UncertaintyMaps, ViewStemIsFileSafe) {
  EXPECT_EQ(ViewStem(3, "images/frame 7.png"), "003_images_frame_7");
  EXPECT_EQ(ViewStem(12, "a.b.jpg"), "012_a_b");
}

}  // namespace
}  // namespace plantnerf::uncertainty
