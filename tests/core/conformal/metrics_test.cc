// ECE, AUSE, NLL, coverage and interval widths on hand-made cases; the χ₃ baseline; the
// method-comparison table on synthetic plants.
#include "core/conformal/metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "core/conformal/baselines.h"
#include "core/conformal/evaluate.h"
#include "core/conformal/interval.h"
#include "core/conformal/quantile.h"
#include "core/util/check.h"
#include "core/util/rng.h"
#include "core/util/threads.h"
#include "tests/testing.h"

namespace plantnerf::conformal {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Residuals drawn from exactly the Gaussian the uncertainty claims: e = σ·‖z‖, z ~ N(0, I₃).
PlantResiduals GaussianPlant(const std::string& name, int rays, double miscalibration, Rng* rng) {
  PlantResiduals p;
  p.plant = name;
  for (int j = 0; j < rays; ++j) {
    const double u_al = std::exp(rng->Uniform(std::log(1e-3), std::log(3e-2)));
    const double u_ep = std::exp(rng->Uniform(std::log(1e-4), std::log(1e-2)));
    const double sigma = std::sqrt(u_al + u_ep + kDefaultEpsilon) * miscalibration;
    const double x = rng->Normal(), y = rng->Normal(), z = rng->Normal();
    p.error.push_back(static_cast<float>(sigma * std::sqrt(x * x + y * y + z * z)));
    p.u_al.push_back(static_cast<float>(u_al));
    p.u_ep.push_back(static_cast<float>(u_ep));
  }
  return p;
}

TEST(Chi3, KnownValues) {
  // χ²₃ quantiles: 0.90 → 6.2514, 0.95 → 7.8147, 0.99 → 11.3449 (standard tables).
  EXPECT_NEAR(Chi3Quantile(0.90), std::sqrt(6.251389), 1e-5);
  EXPECT_NEAR(Chi3Quantile(0.95), std::sqrt(7.814728), 1e-5);
  EXPECT_NEAR(Chi3Quantile(0.99), std::sqrt(11.344867), 1e-5);
  EXPECT_NEAR(UncalibratedScale(0.1), std::sqrt(6.251389), 1e-5);
  for (double p : {0.01, 0.3, 0.5, 0.77, 0.999}) EXPECT_NEAR(Chi3Cdf(Chi3Quantile(p)), p, 1e-12);
  EXPECT_EQ(Chi3Quantile(0.0), 0.0);
  EXPECT_EQ(Chi3Quantile(1.0), kInf);
  EXPECT_THROW(Chi3Quantile(1.5), UserError);
}

TEST(Coverage, PooledAndPerPlant) {
  const std::vector<PlantScores> plants = {{"a", {0.1f, 0.2f, 0.3f, 0.4f}}, {"b", {0.5f, 0.6f}}};
  const CoverageReport r = ComputeCoverage(plants, 0.35);
  EXPECT_DOUBLE_EQ(r.pooled, 3.0 / 6.0);
  ASSERT_EQ(r.per_plant.size(), 2u);
  EXPECT_DOUBLE_EQ(r.per_plant[0], 0.75);
  EXPECT_DOUBLE_EQ(r.per_plant[1], 0.0);
  EXPECT_DOUBLE_EQ(r.mean_per_plant, 0.375);
  EXPECT_DOUBLE_EQ(r.min_per_plant, 0.0);
  EXPECT_DOUBLE_EQ(r.max_per_plant, 0.75);
  EXPECT_EQ(r.num_rays, 6);
  EXPECT_DOUBLE_EQ(ComputeCoverage(plants, kInf).pooled, 1.0);
  EXPECT_DOUBLE_EQ(Coverage(std::vector<float>{0.3f}, 0.3f), 1.0);  // boundary counts as covered
}

TEST(Coverage, CurveMatchesLinearScan) {
  Rng rng(testing::kTestSeed + 7);
  std::vector<float> s(5000);
  for (float& v : s) v = static_cast<float>(std::abs(rng.Normal()));
  s[10] = s[11];  // a tie
  const CoverageCurve curve(s);
  for (double q : {0.0, 0.1, 0.5, 1.0, 2.0, 10.0, static_cast<double>(s[11])}) {
    EXPECT_DOUBLE_EQ(curve.At(q), Coverage(s, q)) << q;
  }
  EXPECT_EQ(curve.At(kInf), 1.0);
  EXPECT_EQ(CoverageCurve({}).At(1.0), 0.0);
  EXPECT_THROW(CoverageCurve({-1.0f}), UserError);
}

TEST(Interval, HalfWidthMapAndWidth) {
  std::vector<float> u = {0.0f, 0.01f, 0.04f, -1e-9f};
  std::vector<float> h(u.size());
  FillHalfWidthMap(u, 2.0, 1e-6, h);
  EXPECT_NEAR(h[0], 2.0 * std::sqrt(1e-6), 1e-7);
  EXPECT_NEAR(h[1], 2.0 * std::sqrt(0.01 + 1e-6), 1e-6);
  EXPECT_NEAR(h[2], 2.0 * std::sqrt(0.04 + 1e-6), 1e-6);
  EXPECT_NEAR(h[3], 2.0 * std::sqrt(1e-6), 1e-7);  // tiny negative U (rounding) clamps to 0
  EXPECT_NEAR(MeanIntervalWidth(u, 2.0, 1e-6), 2.0 * (h[0] + h[1] + h[2] + h[3]) / 4.0, 1e-6);
  FillHalfWidthMap(u, kInf, 1e-6, h);
  for (float v : h) EXPECT_EQ(v, std::numeric_limits<float>::infinity());
  EXPECT_EQ(MeanIntervalWidth(u, kInf, 1e-6), kInf);
  // The threaded path gives the same numbers.
  std::vector<float> big(300000), h1(big.size()), h2(big.size());
  for (size_t i = 0; i < big.size(); ++i) big[i] = static_cast<float>(i % 1000) * 1e-4f;
  FillHalfWidthMap(big, 1.7, 1e-6, h1);
  ThreadPool pool(2);
  FillHalfWidthMap(big, 1.7, 1e-6, h2, &pool);
  EXPECT_EQ(h1, h2);
  // InInterval agrees with the score: ‖c − ĉ‖ = 0.5, U = 0.04: s ≈ 2.5.
  const float pred[3] = {0.5f, 0.5f, 0.5f}, truth[3] = {0.8f, 0.9f, 0.5f};
  EXPECT_TRUE(InInterval(pred, truth, 0.04, 2.6, 1e-6));
  EXPECT_FALSE(InInterval(pred, truth, 0.04, 2.4, 1e-6));
}

TEST(Ece, PerfectlyCalibratedGaussianIsNearZero) {
  Rng rng(testing::kTestSeed);
  const int n = 100000;
  const PlantResiduals p = GaussianPlant("g", n, 1.0, &rng);
  const std::vector<float> s = p.Scores(UncertaintySource::kTotal, kDefaultEpsilon, "g").scores;
  const ReliabilityCurve curve =
      ComputeReliability(s, [](double a) { return UncalibratedScale(a); });
  ASSERT_EQ(curve.nominal.size(), 99u);
  EXPECT_DOUBLE_EQ(curve.nominal.front(), 0.01);
  EXPECT_DOUBLE_EQ(curve.nominal.back(), 0.99);
  // Each level's empirical coverage is a binomial proportion with s.d. ≤ 0.5/sqrt(n) = 0.0016;
  // the mean absolute deviation is below 4 s.d. with overwhelming probability.
  EXPECT_LT(curve.ece, 4.0 * 0.5 / std::sqrt(n));
  // Overconfident uncertainty (errors twice as large) gives a large ECE.
  const PlantResiduals bad = GaussianPlant("b", n, 2.0, &rng);
  const std::vector<float> sb = bad.Scores(UncertaintySource::kTotal, kDefaultEpsilon, "b").scores;
  EXPECT_GT(ComputeReliability(sb, [](double a) { return UncalibratedScale(a); }).ece, 0.2);
  // Hand case: scores {1, 2}; scale ≡ 1.5 covers half at every level: ECE = mean |c − 0.5|.
  const std::vector<float> two = {1.0f, 2.0f};
  double expected = 0.0;
  for (int i = 1; i <= 99; ++i) expected += std::abs(i / 100.0 - 0.5);
  EXPECT_NEAR(ComputeReliability(two, [](double) { return 1.5; }).ece, expected / 99, 1e-12);
}

TEST(Ause, OracleUncertaintyGivesZeroAndRandomDoesNot) {
  Rng rng(testing::kTestSeed + 3);
  std::vector<float> e(1000), u_oracle(1000), u_random(1000);
  for (int i = 0; i < 1000; ++i) {
    e[i] = static_cast<float>(std::abs(rng.Normal()));
    u_oracle[i] = e[i] * e[i];  // any increasing function of the error
    u_random[i] = rng.Uniform();
  }
  const SparsificationCurve oracle = ComputeSparsification(e, u_oracle);
  EXPECT_EQ(oracle.ause, 0.0);
  ASSERT_EQ(oracle.fraction_removed.size(), 100u);
  EXPECT_DOUBLE_EQ(oracle.fraction_removed[1], 0.01);
  const SparsificationCurve random = ComputeSparsification(e, u_random);
  EXPECT_GT(random.ause, 0.1);
  for (size_t i = 0; i < random.oracle.size(); ++i)
    EXPECT_LE(random.oracle[i], random.by_uncertainty[i] + 1e-12);
  // Hand case: errors {3, 1}, steps = 2: removal of 0 then 1 ray. Oracle removes 3 → RMSE 1;
  // reversed uncertainty removes 1 → RMSE 3. Start: sqrt((9+1)/2). AUSE = (0 + (3 − 1))/2 = 1.
  const std::vector<float> he = {3.0f, 1.0f}, hu = {0.0f, 1.0f};
  const SparsificationCurve h = ComputeSparsification(he, hu, 2);
  EXPECT_DOUBLE_EQ(h.oracle[0], std::sqrt(5.0));
  EXPECT_DOUBLE_EQ(h.oracle[1], 1.0);
  EXPECT_DOUBLE_EQ(h.by_uncertainty[1], 3.0);
  EXPECT_DOUBLE_EQ(h.ause, 1.0);
}

TEST(Nll, IsotropicGaussianHandValues) {
  // One ray, e = 0, σ² = 1 (U = 1 − ε): NLL = 1.5·log(2π).
  const double eps = 1e-6;
  EXPECT_NEAR(
      GaussianNll(std::vector<float>{0.0f}, std::vector<float>{static_cast<float>(1.0 - eps)}, eps),
      1.5 * std::log(2.0 * std::numbers::pi), 1e-6);
  // e = 0.3, U = 0.01: 0.09/0.02 + 1.5·log(2π·0.01).
  const double var = 0.01 + eps;
  EXPECT_NEAR(GaussianNll(std::vector<float>{0.3f}, std::vector<float>{0.01f}, eps),
              0.09 / (2 * var) + 1.5 * std::log(2 * std::numbers::pi * var), 1e-5);
  // Expected NLL of calibrated Gaussian data: 1.5 + 1.5·E[log 2πσ²]; the true σ² minimises it.
  Rng rng(testing::kTestSeed + 4);
  const PlantResiduals p = GaussianPlant("g", 20000, 1.0, &rng);
  const std::vector<float> u = p.Uncertainty(UncertaintySource::kTotal);
  std::vector<float> u_small(u), u_big(u);
  for (float& v : u_small) v *= 0.5f;
  for (float& v : u_big) v *= 2.0f;
  const double nll = GaussianNll(p.error, u, eps);
  EXPECT_LT(nll, GaussianNll(p.error, u_small, eps));
  EXPECT_LT(nll, GaussianNll(p.error, u_big, eps));
}

TEST(EvaluateMethods, ConformalFixesMiscalibratedUncertainty) {
  Rng rng(testing::kTestSeed + 5);
  std::vector<PlantResiduals> cal, test;
  // Errors 1.6× larger than the uncertainty claims: uncalibrated MC-Dropout under-covers.
  for (int i = 0; i < 3; ++i)
    cal.push_back(GaussianPlant("cal" + std::to_string(i), 20000, 1.6, &rng));
  for (int i = 0; i < 3; ++i)
    test.push_back(GaussianPlant("test" + std::to_string(i), 20000, 1.6, &rng));
  CoverageOptions options;
  std::string error;
  ASSERT_TRUE(options.IsValid(&error)) << error;
  const std::vector<MethodEvaluation> ev = EvaluateMethods(cal, test, options);
  ASSERT_EQ(ev.size(), StandardMethods().size());
  const MethodEvaluation& conformal = ev[0];
  const MethodEvaluation& crc = ev[1];
  const MethodEvaluation& mc = ev[2];
  ASSERT_EQ(conformal.method.name, "conformal");
  ASSERT_EQ(mc.method.name, "mc_dropout");
  for (size_t i = 0; i < options.alphas.size(); ++i) {
    const double target = 1.0 - options.alphas[i];
    EXPECT_NEAR(conformal.at_alpha[i].coverage.pooled, target, 0.01);
    EXPECT_LT(mc.at_alpha[i].coverage.pooled, target - 0.1);
    ASSERT_EQ(conformal.at_alpha[i].coverage.per_plant.size(), 3u);
    // 3 calibration plants: plant-level guarantee only for α ≥ 0.25, so λ̂ = ∞ here.
    EXPECT_TRUE(std::isinf(crc.at_alpha[i].scale));
  }
  EXPECT_LT(conformal.reliability.ece, 0.01);
  EXPECT_GT(mc.reliability.ece, 0.05);
  EXPECT_GT(conformal.at_alpha[1].mean_width, mc.at_alpha[1].mean_width);
  const Json j = EvaluationToJson(ev);
  EXPECT_EQ(j["methods"][1]["at_alpha"][0]["scale"], "inf");
  EXPECT_THROW(EvaluateMethods({}, test, options), UserError);
  CoverageOptions bad;
  bad.alphas = {0.1, 1.0};
  EXPECT_FALSE(bad.IsValid(&error));
  EXPECT_THROW(EvaluateMethods(cal, test, bad), UserError);
}

TEST(EvaluateMethods, TraceVarianceConvention) {
  // U_al and U_ep stored as traces (3 × the per-channel variance, as files written before the
  // per-channel convention), residuals exactly Gaussian with the per-channel variance: the
  // uncalibrated baseline is nominal only when told; read as per-channel it is √3 too wide.
  Rng rng(testing::kTestSeed + 6);
  auto plant = [&](const std::string& name) {
    PlantResiduals p = GaussianPlant(name, 20000, 1.0, &rng);
    for (size_t j = 0; j < p.size(); ++j) {
      p.u_ep[j] *= 3.0f;
      p.u_al[j] *= 3.0f;
    }
    return p;
  };
  const std::vector<PlantResiduals> cal = {plant("c")}, test = {plant("t")};
  CoverageOptions options;
  options.alphas = {0.1};
  ASSERT_FALSE(options.trace_variances);  // the project's convention: per-channel variances
  const auto per_channel = EvaluateMethods(cal, test, options);
  options.trace_variances = true;
  const auto as_trace = EvaluateMethods(cal, test, options);
  ASSERT_EQ(as_trace[2].method.name, "mc_dropout");
  EXPECT_NEAR(as_trace[2].at_alpha[0].coverage.pooled, 0.9, 0.01);
  EXPECT_GT(per_channel[2].at_alpha[0].coverage.pooled, 0.98);  // √3 too wide
  EXPECT_LT(as_trace[2].nll, per_channel[2].nll);
  // Conformal rows do not depend on the convention.
  EXPECT_EQ(as_trace[0].at_alpha[0].coverage.pooled, per_channel[0].at_alpha[0].coverage.pooled);
}

}  // namespace
}  // namespace plantnerf::conformal
