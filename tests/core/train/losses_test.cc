#include "core/train/losses.h"

#include "core/model/ray_renderer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/util/rng.h"
#include "tests/testing.h"

namespace plantnerf::train {
namespace {

struct Batch {
  std::vector<double> pred, target, beta;
};

Batch RandomBatch(int n, uint64_t seed) {
  Rng rng(seed);
  Batch b;
  for (int i = 0; i < 3 * n; ++i) {
    b.pred.push_back(rng.UniformDouble());
    b.target.push_back(rng.UniformDouble());
  }
  for (int i = 0; i < n; ++i) b.beta.push_back(0.01 + 0.2 * rng.UniformDouble());
  return b;
}

double Value(const LossOptions& o, const Batch& b) {
  return EvaluateLoss<double>(o, b.pred, b.target, b.beta, {}, {}).value;
}

// Central differences on every input of the loss; relative error < 1e-3 (in double it is ~1e-9).
void CheckGradient(const LossOptions& o) {
  Batch b = RandomBatch(7, testing::kTestSeed);
  std::vector<double> d_pred(b.pred.size()), d_beta(b.beta.size());
  EvaluateLoss<double>(o, b.pred, b.target, b.beta, d_pred, d_beta);
  const double h = 1e-6;
  for (size_t i = 0; i < b.pred.size(); ++i) {
    Batch p = b, m = b;
    p.pred[i] += h;
    m.pred[i] -= h;
    const double fd = (Value(o, p) - Value(o, m)) / (2 * h);
    EXPECT_NEAR(d_pred[i], fd, 1e-3 * std::max(1e-6, std::abs(fd))) << "pred " << i;
  }
  for (size_t i = 0; i < b.beta.size(); ++i) {
    Batch p = b, m = b;
    p.beta[i] += h;
    m.beta[i] -= h;
    double fd = (Value(o, p) - Value(o, m)) / (2 * h);
    if (o.kind == LossKind::kBetaNll) {
      // The β-NLL weight is a stop-gradient: differentiate with the weight held fixed.
      LossOptions plain = o;
      plain.kind = LossKind::kNll;
      fd = std::pow(b.beta[i], o.beta_nll_exponent) * (Value(plain, p) - Value(plain, m)) / (2 * h);
    }
    EXPECT_NEAR(d_beta[i], fd, 1e-3 * std::max(1e-6, std::abs(fd))) << "beta " << i;
  }
}

TEST(Losses, NllGradientMatchesFiniteDifferences) {
  LossOptions o;
  o.kind = LossKind::kNll;
  CheckGradient(o);
}

TEST(Losses, BetaNllGradientMatchesFiniteDifferencesWithStopGradWeight) {
  LossOptions o;
  o.kind = LossKind::kBetaNll;
  CheckGradient(o);
}

TEST(Losses, MseGradientMatchesFiniteDifferences) {
  LossOptions o;
  o.kind = LossKind::kMse;
  CheckGradient(o);
}

TEST(Losses, NllHandComputedValue) {
  // One ray: diff (0.1, 0.2, −0.2), ‖·‖² = 0.09, β = 0.05 per channel:
  // 0.09 / 0.1 + 1.5 log 0.05 = 0.9 − 4.493598408 = −3.593598408.
  LossOptions o;
  const std::vector<double> pred = {0.6, 0.7, 0.3}, target = {0.5, 0.5, 0.5}, beta = {0.05};
  const auto r = EvaluateLoss<double>(o, pred, target, beta, {}, {});
  EXPECT_NEAR(r.value, 0.9 + 1.5 * std::log(0.05), 1e-12);
  EXPECT_NEAR(r.value, -3.593598408, 1e-8);
  EXPECT_NEAR(r.mse, 0.03, 1e-12);
  o.kind = LossKind::kBetaNll;
  EXPECT_NEAR(EvaluateLoss<double>(o, pred, target, beta, {}, {}).value,
              std::sqrt(0.05) * (0.9 + 1.5 * std::log(0.05)), 1e-12);
  o.kind = LossKind::kMse;
  EXPECT_NEAR(EvaluateLoss<double>(o, pred, target, beta, {}, {}).value, 0.03, 1e-12);
}

TEST(Losses, NllOptimalBetaIsThePerChannelSquaredError) {
  // β is a per-channel variance: for a fixed residual ∂L/∂β = 0 at β = ‖ĉ−c‖²/3 (here 0.09/3),
  // for the NLL and for β-NLL (its weight is a stop-gradient, so it only rescales ∂L/∂β). The
  // summed squared error 0.09 is NOT a stationary point.
  for (LossKind kind : {LossKind::kNll, LossKind::kBetaNll}) {
    LossOptions o;
    o.kind = kind;
    const std::vector<double> pred = {0.6, 0.7, 0.3}, target = {0.5, 0.5, 0.5};
    std::vector<double> beta = {0.03}, d_pred(3), d_beta(1);
    EvaluateLoss<double>(o, pred, target, beta, d_pred, d_beta);
    EXPECT_NEAR(d_beta[0], 0.0, 1e-12) << LossKindName(kind);
    beta = {0.09};
    EvaluateLoss<double>(o, pred, target, beta, d_pred, d_beta);
    EXPECT_GT(d_beta[0], 1.0) << LossKindName(kind);
  }
}

TEST(Losses, BetaBelowFloorIsClampedWithZeroGradient) {
  LossOptions o;
  o.min_beta = 1e-3;
  const std::vector<double> pred = {0.6, 0.7, 0.3}, target = {0.5, 0.5, 0.5}, beta = {0.0};
  std::vector<double> d_pred(3), d_beta(1);
  const auto r = EvaluateLoss<double>(o, pred, target, beta, d_pred, d_beta);
  EXPECT_TRUE(std::isfinite(r.value));
  EXPECT_EQ(d_beta[0], 0.0);
  EXPECT_NEAR(d_pred[0], 0.1 / 1e-3, 1e-9);
}

TEST(Losses, FloatAgreesWithDouble) {
  Batch b = RandomBatch(1000, testing::kTestSeed + 1);
  std::vector<float> pf(b.pred.begin(), b.pred.end()), tf(b.target.begin(), b.target.end()),
      bf(b.beta.begin(), b.beta.end());
  LossOptions o;
  const double vd = Value(o, b);
  const float vf = EvaluateLoss<float>(o, pf, tf, bf, {}, {}).value;
  EXPECT_NEAR(vf, vd, 1e-4 * std::abs(vd) + 1e-5);
}

TEST(Losses, EmptyBatchIsZero) {
  LossOptions o;
  const auto r = EvaluateLoss<double>(o, {}, {}, {}, {}, {});
  EXPECT_EQ(r.value, 0.0);
}

TEST(Losses, NamesRoundTripAndDefaultsAreValid) {
  for (LossKind k : {LossKind::kNll, LossKind::kBetaNll, LossKind::kMse}) {
    EXPECT_EQ(LossKindFromName(LossKindName(k)), k);
  }
  EXPECT_FALSE(LossKindFromName("l1").has_value());
  std::string error;
  EXPECT_TRUE(LossOptions().IsValid(&error)) << error;
  LossOptions bad;
  bad.beta_nll_exponent = 2;
  EXPECT_FALSE(bad.IsValid(&error));
}

TEST(Losses, Psnr) {
  EXPECT_NEAR(model::PsnrFromMse(1e-3), 30.0, 1e-12);
  EXPECT_TRUE(std::isinf(model::PsnrFromMse(0.0)));
  EXPECT_TRUE(std::isnan(model::PsnrFromMse(std::nan(""))));
}

}  // namespace
}  // namespace plantnerf::train
