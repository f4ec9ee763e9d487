// EstimateBackground: the median colour of a band along the image borders, the agreement that
// says how uniform the backdrop is, and the training stage using it when no background is set.
#include "core/model/background_estimate.h"

#include <gtest/gtest.h>

#include "core/util/check.h"
#include "core/util/rng.h"
#include "tests/core/train/synthetic_scene.h"

namespace plantnerf::model {
namespace {

// Views of the sphere scene with their black backdrop replaced by `rgb`; in `noisy_views` the
// backdrop is uniform noise instead (a cluttered room).
TrainingData Backdrop(const Eigen::Vector3f& rgb, int noisy_views = 0) {
  std::vector<ViewInput> views = train::scene::MakeSphereViews(8, 48);
  Rng rng(3);
  for (size_t v = 0; v < views.size(); ++v) {
    Image& im = views[v].image;
    for (int row = 0; row < im.height; ++row) {
      for (int col = 0; col < im.width; ++col) {
        if (im.at(col, row, 0) + im.at(col, row, 1) + im.at(col, row, 2) > 0) continue;  // sphere
        for (int c = 0; c < 3; ++c) {
          im.at(col, row, c) = static_cast<int>(v) < noisy_views ? rng.Uniform() : rgb[c];
        }
      }
    }
  }
  return TrainingData::FromImages(views, train::scene::SphereBounds(), {});
}

TEST(EstimateBackground, AUniformBackdropIsFoundExactly) {
  for (const Eigen::Vector3f rgb : {Eigen::Vector3f(1, 1, 1), Eigen::Vector3f(0, 0, 0),
                                    Eigen::Vector3f(0.5f, 0.5f, 0.5f), Eigen::Vector3f(0.8f, 0.4f, 0.1f)}) {
    const BackgroundEstimate e = EstimateBackground(Backdrop(rgb));
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(e.rgb[c], rgb[c], 1.0 / 65535 + 1e-6) << c;
    EXPECT_GT(e.agreement, 0.95);
    EXPECT_GT(e.pixels, 0);
    EXPECT_NE(e.Describe().find("border"), std::string::npos);
  }
}

TEST(EstimateBackground, ClutterLowersTheAgreementButKeepsTheMajorityColour) {
  // 3 of the 7 training views have a noisy backdrop: the median stays on the uniform colour.
  const BackgroundEstimate e = EstimateBackground(Backdrop({0.3f, 0.6f, 0.9f}, 3));
  EXPECT_NEAR(e.rgb[0], 0.3, 0.02);
  EXPECT_NEAR(e.rgb[1], 0.6, 0.02);
  EXPECT_NEAR(e.rgb[2], 0.9, 0.02);
  EXPECT_LT(e.agreement, 0.75);
  EXPECT_GT(e.agreement, 0.4);
}

TEST(EstimateBackground, BadOptionsAreInvariantErrors) {
  BackgroundEstimateOptions o;
  o.border_fraction = 0;
  std::string error;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("border_fraction"), std::string::npos);
  EXPECT_THROW(EstimateBackground(Backdrop({1, 1, 1}), o), InvariantError);
}

}  // namespace
}  // namespace plantnerf::model
