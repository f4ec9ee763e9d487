// PSNR and SSIM: known values and a brute-force reference of the SSIM formula.
#include "core/eval/image_metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/util/check.h"
#include "core/util/rng.h"
#include "tests/testing.h"

namespace plantnerf::eval {
namespace {

ImageView View(const std::vector<float>& v, int w, int h, int c) { return {v, w, h, c}; }

// Direct 2-D evaluation of Wang et al.'s formula at every valid window position, one channel.
double ReferenceSsim(const std::vector<float>& a, const std::vector<float>& b, int w, int h) {
  const int k = 11, r = 5;
  const double sigma = 1.5, c1 = 0.01 * 0.01, c2 = 0.03 * 0.03;
  std::vector<double> win(k * k);
  double sum = 0.0;
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx)
      sum += win[(dy + r) * k + dx + r] = std::exp(-(dx * dx + dy * dy) / (2 * sigma * sigma));
  for (double& v : win) v /= sum;
  double total = 0.0;
  int count = 0;
  for (int y = r; y < h - r; ++y) {
    for (int x = r; x < w - r; ++x) {
      double mx = 0, my = 0, sxx = 0, syy = 0, sxy = 0;
      for (int dy = -r; dy <= r; ++dy) {
        for (int dx = -r; dx <= r; ++dx) {
          const double g = win[(dy + r) * k + dx + r];
          const double va = a[(y + dy) * w + x + dx], vb = b[(y + dy) * w + x + dx];
          mx += g * va;
          my += g * vb;
          sxx += g * va * va;
          syy += g * vb * vb;
          sxy += g * va * vb;
        }
      }
      const double vx = sxx - mx * mx, vy = syy - my * my, cxy = sxy - mx * my;
      total += (2 * mx * my + c1) * (2 * cxy + c2) / ((mx * mx + my * my + c1) * (vx + vy + c2));
      ++count;
    }
  }
  return total / count;
}

TEST(Psnr, KnownValues) {
  std::vector<float> a(4 * 4 * 3, 0.5f), b(a);
  EXPECT_TRUE(std::isinf(Psnr(View(a, 4, 4, 3), View(b, 4, 4, 3))));
  for (float& v : b) v += 0.1f;  // MSE = 0.01 → 20 dB
  EXPECT_NEAR(Psnr(View(a, 4, 4, 3), View(b, 4, 4, 3)), 20.0, 1e-5);
  EXPECT_NEAR(Psnr(View(a, 4, 4, 3), View(b, 4, 4, 3), 255.0), 20.0 + 20.0 * std::log10(255.0),
              1e-4);
  const std::vector<float> small(2 * 2 * 3, 0.0f);
  EXPECT_THROW(Psnr(View(a, 4, 4, 3), View(small, 2, 2, 3)), UserError);
  EXPECT_THROW(Psnr(View(a, 5, 4, 3), View(a, 5, 4, 3)), UserError);  // buffer size mismatch
}

TEST(Ssim, IdenticalImagesGiveOne) {
  Rng rng(testing::kTestSeed);
  std::vector<float> a(32 * 24 * 3);
  for (float& v : a) v = rng.Uniform();
  EXPECT_NEAR(Ssim(View(a, 32, 24, 3), View(a, 32, 24, 3)), 1.0, 1e-12);
}

TEST(Ssim, MatchesReferenceFormula) {
  Rng rng(testing::kTestSeed + 1);
  const int w = 23, h = 17;
  std::vector<float> a(w * h), b(w * h);
  for (int i = 0; i < w * h; ++i) {
    a[i] = rng.Uniform();
    b[i] = std::clamp(a[i] + 0.2f * static_cast<float>(rng.Normal()), 0.0f, 1.0f);
  }
  const double ours = Ssim(View(a, w, h, 1), View(b, w, h, 1));
  EXPECT_NEAR(ours, ReferenceSsim(a, b, w, h), 1e-10);
  EXPECT_LT(ours, 0.9);
  EXPECT_GT(ours, 0.0);
}

TEST(Ssim, ConstantImagesAnalytic) {
  // Constants a, b: σ = 0, so SSIM = (2ab + C1)/(a² + b² + C1).
  const std::vector<float> a(16 * 16, 0.6f), b(16 * 16, 0.4f);
  const double c1 = 1e-4;
  EXPECT_NEAR(Ssim(View(a, 16, 16, 1), View(b, 16, 16, 1)),
              (2 * 0.6 * 0.4 + c1) / (0.36 + 0.16 + c1), 1e-6);
  EXPECT_THROW(Ssim(View(std::vector<float>(100, 0.f), 10, 10, 1),
                    View(std::vector<float>(100, 0.f), 10, 10, 1)),
               UserError);
}

TEST(SsimOptions, DefaultsAreValid) {
  std::string error;
  EXPECT_TRUE(SsimOptions().IsValid(&error)) << error;
  SsimOptions bad;
  bad.window_size = 10;
  EXPECT_FALSE(bad.IsValid(&error));
}

}  // namespace
}  // namespace plantnerf::eval
