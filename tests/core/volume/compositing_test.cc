// Compositing forward/backward and the distortion loss: values against direct formulas and
// gradients against finite differences (float, 5-point stencil; steps and tolerances beside
// each check, see tests/core/field/gradient_check.h).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/util/rng.h"
#include "core/util/threads.h"
#include "core/volume/compositing.h"
#include "tests/core/field/gradient_check.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {

using testing::FiniteDifference;
using testing::RelativeError;

struct Scene {
  std::vector<int64_t> offsets;
  std::vector<float> sigma, rgb, beta, t0, t1;
  CompositeInput Input() const {
    CompositeInput in;
    in.offsets = offsets.data();
    in.n_rays = static_cast<int64_t>(offsets.size()) - 1;
    in.sigma = sigma.data();
    in.rgb = rgb.data();
    in.beta = beta.data();
    in.t_start = t0.data();
    in.t_end = t1.data();
    in.background[0] = 0.2f;
    in.background[1] = 0.5f;
    in.background[2] = 0.9f;
    in.beta_min = 1e-3f;
    return in;
  }
};

// Rays with 0…k samples, random σ, colours, β and increasing intervals.
Scene RandomScene(int n_rays, int max_samples, uint64_t seed) {
  Rng rng(seed);
  Scene s;
  s.offsets.push_back(0);
  for (int r = 0; r < n_rays; ++r) {
    const int k = r == 0 ? 0 : 1 + static_cast<int>(rng.UniformInt(max_samples));
    float t = 0.1f + 0.2f * rng.Uniform();
    for (int i = 0; i < k; ++i) {
      const float dt = 0.01f + 0.1f * rng.Uniform();
      s.t0.push_back(t);
      s.t1.push_back(t + dt);
      t += dt + (rng.Uniform() < 0.3f ? 0.05f : 0.0f);  // occasional skipped gap
      s.sigma.push_back(rng.Uniform() < 0.2f ? 0.0f : 15.0f * rng.Uniform());
      for (int c = 0; c < 3; ++c) s.rgb.push_back(rng.Uniform());
      s.beta.push_back(0.001f + 0.2f * rng.Uniform());
    }
    s.offsets.push_back(static_cast<int64_t>(s.sigma.size()));
  }
  return s;
}

TEST(Compositing, ForwardMatchesDirectFormula) {
  Scene s = RandomScene(20, 12, testing::kTestSeed);
  const CompositeInput in = s.Input();
  RayOutput out;
  CompositeForward(in, &out);
  for (int64_t r = 0; r < in.n_rays; ++r) {
    double T = 1.0, c[3] = {0, 0, 0}, beta = 0, depth = 0, opacity = 0;
    for (int64_t i = s.offsets[r]; i < s.offsets[r + 1]; ++i) {
      const double alpha = 1.0 - std::exp(-double(s.sigma[i]) * (s.t1[i] - s.t0[i]));
      const double w = T * alpha;
      EXPECT_NEAR(out.weights[i], w, 1e-6);
      for (int k = 0; k < 3; ++k) c[k] += w * s.rgb[3 * i + k];
      beta += w * s.beta[i];
      depth += w * 0.5 * (s.t0[i] + s.t1[i]);
      opacity += w;
      T *= 1.0 - alpha;
    }
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(out.rgb[3 * r + k], c[k] + T * in.background[k], 1e-5);
    EXPECT_NEAR(out.u_al[r], beta + 1e-3, 1e-6);
    EXPECT_NEAR(out.depth[r], depth, 1e-5);
    EXPECT_NEAR(out.opacity[r], opacity, 1e-6);
    EXPECT_NEAR(out.transmittance_end[r], T, 1e-6);
  }
  // Ray 0 has no samples: pure background, β_min, zero depth/opacity.
  EXPECT_FLOAT_EQ(out.rgb[0], 0.2f);
  EXPECT_FLOAT_EQ(out.rgb[2], 0.9f);
  EXPECT_FLOAT_EQ(out.u_al[0], 1e-3f);
  EXPECT_EQ(out.opacity[0], 0.0f);
  // The thread pool does not change the result.
  ThreadPool pool(2);
  Scene big = RandomScene(600, 10, 3);
  RayOutput a, b;
  CompositeForward(big.Input(), &a);
  CompositeForward(big.Input(), &b, &pool);
  EXPECT_EQ(a.rgb, b.rgb);
  EXPECT_EQ(a.weights, b.weights);
}

// All outputs at once plus a loss on the weights: L = Σ gc·colour + gβ·u_al + gd·depth +
// go·opacity + Σ gw·w. σ step 2^-6 (τ = σ·δ ≤ 1.7 and ∂τ/∂σ = δ ≤ 0.11, so the O(h⁴) stencil
// error is ~1e-9 while float rounding of the loss stays ≪ h·|g|), tol 1e-3; colour and β are linear:
// step 2^-8, tol 1e-4.
TEST(Compositing, BackwardMatchesFiniteDifferences) {
  Scene s = RandomScene(8, 10, testing::kTestSeed + 1);
  Rng rng(5);
  const int64_t n_rays = static_cast<int64_t>(s.offsets.size()) - 1;
  const int64_t n = s.offsets.back();
  std::vector<float> gc(3 * n_rays), gb(n_rays), gd(n_rays), go(n_rays), gw(n);
  for (auto* v : {&gc, &gb, &gd, &go, &gw})
    for (float& g : *v) g = 2.0f * rng.Uniform() - 1.0f;
  RayOutput out;
  auto loss = [&] {
    CompositeForward(s.Input(), &out);
    double L = 0.0;
    for (int64_t r = 0; r < n_rays; ++r) {
      for (int k = 0; k < 3; ++k) L += double(gc[3 * r + k]) * out.rgb[3 * r + k];
      L += double(gb[r]) * out.u_al[r] + double(gd[r]) * out.depth[r] +
           double(go[r]) * out.opacity[r];
    }
    for (int64_t i = 0; i < n; ++i) L += double(gw[i]) * out.weights[i];
    return L;
  };
  loss();
  CompositeGrad grad;
  grad.d_rgb = gc.data();
  grad.d_u_al = gb.data();
  grad.d_depth = gd.data();
  grad.d_opacity = go.data();
  grad.d_weights = gw.data();
  SampleGrad sg;
  CompositeBackward(s.Input(), out, grad, &sg);
  std::vector<double> fd, an;
  for (int64_t i = 0; i < n; ++i) {
    if (s.sigma[i] < 0.1f) continue;  // the stencil must not cross the clamp at σ = 0
    fd.push_back(FiniteDifference(loss, &s.sigma[i], 1.0f / 64));
    an.push_back(sg.d_sigma[i]);
  }
  EXPECT_LT(RelativeError(fd, an), 1e-3) << "sigma";
  fd.clear();
  an.clear();
  for (int64_t i = 0; i < 3 * n; ++i) {
    fd.push_back(FiniteDifference(loss, &s.rgb[i], 1.0f / 256));
    an.push_back(sg.d_rgb[i]);
  }
  EXPECT_LT(RelativeError(fd, an), 1e-4) << "rgb";
  fd.clear();
  an.clear();
  for (int64_t i = 0; i < n; ++i) {
    fd.push_back(FiniteDifference(loss, &s.beta[i], 1.0f / 256));
    an.push_back(sg.d_beta[i]);
  }
  EXPECT_LT(RelativeError(fd, an), 1e-4) << "beta";
}

TEST(Compositing, ExtremeDensitiesStayFinite) {
  Scene s;
  s.offsets = {0, 4};
  s.sigma = {1e30f, NAN, -5.0f, INFINITY};
  s.t0 = {0.0f, 0.1f, 0.2f, 0.3f};
  s.t1 = {0.1f, 0.2f, 0.3f, 0.4f};
  s.rgb.assign(12, 0.5f);
  s.beta.assign(4, 0.1f);
  RayOutput out;
  CompositeForward(s.Input(), &out);
  for (float v : out.rgb) EXPECT_TRUE(std::isfinite(v));
  EXPECT_NEAR(out.opacity[0], 1.0f, 1e-6);
  std::vector<float> g(3, 1.0f), one(1, 1.0f);
  CompositeGrad grad;
  grad.d_rgb = g.data();
  grad.d_u_al = one.data();
  grad.d_depth = one.data();
  grad.d_opacity = one.data();
  SampleGrad sg;
  CompositeBackward(s.Input(), out, grad, &sg);
  for (float v : sg.d_sigma) EXPECT_TRUE(std::isfinite(v));
  for (float v : sg.d_rgb) EXPECT_TRUE(std::isfinite(v));
}

// Brute-force O(n²) distortion of one ray in double.
double BruteDistortion(const std::vector<float>& w, const std::vector<float>& t0,
                       const std::vector<float>& t1, int64_t b, int64_t e, bool normalize) {
  const double lo = normalize ? t0[b] : 0.0;
  const double scale = normalize ? 1.0 / (double(t1[e - 1]) - t0[b]) : 1.0;
  double L = 0.0;
  for (int64_t i = b; i < e; ++i) {
    const double mi = (0.5 * (t0[i] + t1[i]) - lo) * scale;
    for (int64_t j = b; j < e; ++j) {
      const double mj = (0.5 * (t0[j] + t1[j]) - lo) * scale;
      L += double(w[i]) * w[j] * std::abs(mi - mj);
    }
    L += double(w[i]) * w[i] * (double(t1[i]) - t0[i]) * scale / 3.0;
  }
  return L;
}

TEST(DistortionLoss, MatchesBruteForceAndFiniteDifferences) {
  for (bool normalize : {false, true}) {
    Scene s = RandomScene(9, 14, testing::kTestSeed + 2);
    RayOutput out;
    CompositeForward(s.Input(), &out);
    const int64_t n_rays = static_cast<int64_t>(s.offsets.size()) - 1;
    std::vector<float> d_w;
    const double L = DistortionLoss(s.offsets.data(), n_rays, out.weights.data(), s.t0.data(),
                                    s.t1.data(), normalize, &d_w);
    double brute = 0.0;
    int rays = 0;
    for (int64_t r = 0; r < n_rays; ++r) {
      if (s.offsets[r + 1] == s.offsets[r]) continue;
      brute += BruteDistortion(out.weights, s.t0, s.t1, s.offsets[r], s.offsets[r + 1], normalize);
      ++rays;
    }
    EXPECT_NEAR(L, brute / rays, 1e-6 * std::max(1.0, brute));
    // Quadratic in w: the 5-point stencil is exact up to rounding. h = 2^-8, tol 1e-4.
    std::vector<float> w = out.weights;
    auto loss = [&] {
      return DistortionLoss(s.offsets.data(), n_rays, w.data(), s.t0.data(), s.t1.data(),
                            normalize, nullptr);
    };
    std::vector<double> fd, an;
    for (size_t i = 0; i < w.size(); ++i) {
      fd.push_back(FiniteDifference(loss, &w[i], 1.0f / 256));
      an.push_back(d_w[i]);
    }
    EXPECT_LT(RelativeError(fd, an), 1e-4) << "normalize " << normalize;
  }
}

// The chain σ → weights → distortion, through CompositeBackward's d_weights input.
// σ step 2^-6 (as above), tol 1e-3.
TEST(DistortionLoss, GradientThroughCompositingMatchesFiniteDifferences) {
  Scene s = RandomScene(6, 10, testing::kTestSeed + 3);
  const int64_t n_rays = static_cast<int64_t>(s.offsets.size()) - 1;
  RayOutput out;
  auto loss = [&] {
    CompositeForward(s.Input(), &out);
    return DistortionLoss(s.offsets.data(), n_rays, out.weights.data(), s.t0.data(), s.t1.data(),
                          true, nullptr);
  };
  loss();
  std::vector<float> d_w;
  DistortionLoss(s.offsets.data(), n_rays, out.weights.data(), s.t0.data(), s.t1.data(), true,
                 &d_w);
  CompositeGrad grad;
  grad.d_weights = d_w.data();
  SampleGrad sg;
  CompositeBackward(s.Input(), out, grad, &sg);
  std::vector<double> fd, an;
  for (size_t i = 0; i < s.sigma.size(); ++i) {
    if (s.sigma[i] < 0.1f) continue;
    fd.push_back(FiniteDifference(loss, &s.sigma[i], 1.0f / 64));
    an.push_back(sg.d_sigma[i]);
  }
  EXPECT_LT(RelativeError(fd, an), 1e-3);
  // A single opaque sample has only the δ/3 term; two equal far-apart peaks cost more than one.
  std::vector<int64_t> off = {0, 3};
  std::vector<float> t0 = {0.0f, 0.4f, 0.9f}, t1 = {0.1f, 0.5f, 1.0f};
  std::vector<float> one_peak = {1.0f, 0.0f, 0.0f}, two_peaks = {0.5f, 0.0f, 0.5f};
  const double l1 = DistortionLoss(off.data(), 1, one_peak.data(), t0.data(), t1.data(), true,
                                   nullptr);
  const double l2 = DistortionLoss(off.data(), 1, two_peaks.data(), t0.data(), t1.data(), true,
                                   nullptr);
  EXPECT_NEAR(l1, 0.1 / 3.0, 1e-6);
  EXPECT_GT(l2, l1);
}

}  // namespace
}  // namespace plantnerf
