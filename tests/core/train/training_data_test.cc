#include "core/model/training_data.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <utility>

#include "core/util/check.h"
#include "tests/core/train/synthetic_scene.h"
#include "tests/testing.h"

namespace plantnerf::train {
namespace {

TEST(TrainingData, DefaultOptionsAreValid) {
  std::string error;
  EXPECT_TRUE(model::TrainingDataOptions().IsValid(&error)) << error;
}

TEST(TrainingData, SplitBoxAndRays) {
  model::TrainingDataOptions o;
  const model::TrainingData data = model::TrainingData::FromImages(scene::MakeSphereViews(9, 16),
                                                     scene::SphereBounds(), o);
  EXPECT_EQ(data.heldout_views(), (std::vector<int>{0, 8}));
  EXPECT_EQ(data.train_views().size(), 7u);
  EXPECT_EQ(data.NumTrainRays(), 7 * 256);
  // The box contains the bounds with the margin.
  const SceneBox& box = data.scene_box();
  EXPECT_LE(box.min_in_world.x(), -1.0f);
  EXPECT_GE(box.min_in_world.x() + box.scale, 1.0f);
  EXPECT_GT(data.TrainRayHitFraction(), 0.9);
  // The stored colour of a pixel matches a fresh cast of its ray.
  const Ray ray = data.PixelWorldRay(3, 8, 8);
  const Eigen::Vector3d c = scene::CastRay(scene::DefaultSpheres(), ray, Eigen::Vector3d::Zero());
  EXPECT_NEAR(data.views()[3].Color(8, 8, 0), c[0], 1e-4);
  // Sampling is deterministic for a seed.
  model::RayBatch a, b;
  Rng r1(1), r2(1);
  data.SampleTrainBatch(100, &r1, &a);
  data.SampleTrainBatch(100, &r2, &b);
  EXPECT_EQ(a.origins, b.origins);
  EXPECT_EQ(a.rgb, b.rgb);
  for (int64_t i = 0; i < a.size(); ++i) {
    EXPECT_NEAR(Eigen::Map<const Eigen::Vector3f>(&a.directions[3 * i]).norm(), 1.0f, 1e-5f);
  }
  model::RayBatch all;
  data.FixedRays(true, 1 << 20, 5, &all);
  EXPECT_EQ(all.size(), 2 * 256);  // every held-out pixel when fewer than asked
}

TEST(TrainingData, PlantRaysTakeTheirShareOfTheBatch) {
  // Masks mark the left quarter of each image as plant (an eighth of the pixels per view).
  std::vector<model::ViewInput> views = scene::MakeSphereViews(9, 16);
  for (model::ViewInput& v : views) {
    v.mask.assign(16 * 16, 0);
    for (int row = 0; row < 8; ++row) {
      for (int col = 0; col < 4; ++col) v.mask[row * 16 + col] = 1;
    }
  }
  const model::TrainingData data =
      model::TrainingData::FromImages(views, scene::SphereBounds(), {});
  EXPECT_EQ(data.NumTrainPlantRays(), 7 * 32);
  const auto plant_share = [&](double fraction) {
    model::RayBatch batch;
    Rng rng(3);
    data.SampleTrainBatch(8000, &rng, &batch, fraction);
    int plant = 0;
    for (int64_t i = 0; i < batch.size(); ++i) {
      // A plant ray's pixel lies in the masked quarter: find it by its colour and direction.
      bool found = false;
      for (int v : data.train_views()) {
        const model::TrainingView& view = data.views()[v];
        if ((view.center_in_world - Eigen::Map<const Eigen::Vector3f>(&batch.origins[3 * i])).norm() > 1e-6f) continue;
        for (int p = 0; p < 256 && !found; ++p) {
          if (!view.mask[p]) continue;
          const Ray ray = data.PixelWorldRay(v, p % 16, p / 16);
          found = (ray.direction - Eigen::Map<const Eigen::Vector3f>(&batch.directions[3 * i])).norm() < 1e-5f;
        }
      }
      plant += found ? 1 : 0;
    }
    return static_cast<double>(plant) / static_cast<double>(batch.size());
  };
  // Uniform: an eighth of the rays; with 0.5: half from the plant plus an eighth of the rest.
  EXPECT_NEAR(plant_share(0.0), 0.125, 0.02);
  EXPECT_NEAR(plant_share(0.5), 0.5 + 0.5 * 0.125, 0.02);
  // Fraction 0 draws exactly as the uniform sampler.
  model::RayBatch a, b;
  Rng r1(9), r2(9);
  data.SampleTrainBatch(64, &r1, &a);
  data.SampleTrainBatch(64, &r2, &b, 0.0);
  EXPECT_EQ(a.origins, b.origins);
  EXPECT_EQ(a.directions, b.directions);
}

TEST(TrainingData, BackgroundImageIsThePerPixelMedianOfTheMaskedOutPixels) {
  // 9 views of 16×16 (7 train); the plant mask covers the top-left 4×4 block of each view.
  std::vector<model::ViewInput> views = scene::MakeSphereViews(9, 16);
  for (model::ViewInput& v : views) {
    v.mask.assign(16 * 16, 0);
    for (int row = 0; row < 4; ++row) {
      for (int col = 0; col < 4; ++col) v.mask[row * 16 + col] = 1;
    }
  }
  model::TrainingDataOptions o;
  EXPECT_TRUE(model::TrainingData::FromImages(views, scene::SphereBounds(), o).BackgroundImage().empty());
  o.background_image = true;
  const model::TrainingData data = model::TrainingData::FromImages(views, scene::SphereBounds(), o);
  const std::vector<float>& image = data.BackgroundImage();
  ASSERT_EQ(image.size(), 16u * 16u * 3u);
  // A pixel far from the mask: the median over the 7 training views of their colour there.
  for (const auto [col, row] : {std::pair{12, 12}, std::pair{15, 0}, std::pair{0, 15}}) {
    for (int c = 0; c < 3; ++c) {
      std::vector<float> values;
      for (int v : data.train_views()) values.push_back(data.views()[v].Color(col, row, c));
      std::nth_element(values.begin(), values.begin() + 3, values.end());
      EXPECT_NEAR(image[3 * (row * 16 + col) + c], values[3], 1e-6) << col << "," << row;
    }
  }
  // Inside the grown mask every view is plant: the fallback (median of all background pixels),
  // the same colour everywhere there.
  for (int c = 0; c < 3; ++c) EXPECT_EQ(image[c], image[3 * (5 * 16 + 5) + c]);
  // Every batch carries each ray's pixel colour of the image.
  model::RayBatch all;
  data.ViewRays(2, &all);
  ASSERT_EQ(all.background.size(), all.rgb.size());
  EXPECT_EQ(all.background[3 * (12 * 16 + 12) + 1], image[3 * (12 * 16 + 12) + 1]);
  model::RayBatch batch;
  Rng rng(4);
  data.SampleTrainBatch(50, &rng, &batch);
  EXPECT_EQ(batch.background.size(), 150u);
}

TEST(TrainingData, DownscaleHalvesTheImages) {
  model::TrainingDataOptions o;
  o.downscale = 2;
  const model::TrainingData data = model::TrainingData::FromImages(scene::MakeSphereViews(2, 16),
                                                     scene::SphereBounds(), o);
  EXPECT_EQ(data.views()[0].camera.width, 8);
  EXPECT_NEAR(data.views()[0].camera.fx, 1.1 * 8, 1e-9);
}

TEST(TrainingData, SingleViewHoldsNothingOut) {
  const model::TrainingData data = model::TrainingData::FromImages(scene::MakeSphereViews(1, 8),
                                                     scene::SphereBounds(), {});
  EXPECT_TRUE(data.heldout_views().empty());
  ASSERT_FALSE(data.notes().empty());
  EXPECT_NE(data.notes()[0].find("one view"), std::string::npos);
}

TEST(TrainingData, AllBlackImagesAreNoted) {
  const model::TrainingData data = model::TrainingData::FromImages(scene::MakeSphereViews(3, 8, true),
                                                     scene::SphereBounds(), {});
  EXPECT_EQ(data.MeanTrainColor(), 0.0);
  bool noted = false;
  for (const auto& n : data.notes()) noted |= n.find("black") != std::string::npos;
  EXPECT_TRUE(noted);
}

TEST(TrainingData, BoundsThatNoRaySeesAreAUserError) {
  // A box far behind every camera.
  const AlignedBox away(Eigen::Vector3d(100, 100, 100), Eigen::Vector3d(101, 101, 101));
  EXPECT_THROW(model::TrainingData::FromImages(scene::MakeSphereViews(3, 8), away, {}), UserError);
  EXPECT_THROW(model::TrainingData::FromImages(scene::MakeSphereViews(3, 8), AlignedBox(), {}), UserError);
}

TEST(TrainingData, ImageCameraSizeMismatchIsAUserError) {
  auto views = scene::MakeSphereViews(2, 8);
  views[1].camera.width = 9;
  EXPECT_THROW(model::TrainingData::FromImages(std::move(views), scene::SphereBounds(), {}), UserError);
}

}  // namespace
}  // namespace plantnerf::train
