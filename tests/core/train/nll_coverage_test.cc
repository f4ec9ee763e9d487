// The variance convention end to end without a NeRF: β fitted with the trainer's own NLL and its
// gradient to Gaussian residuals of known per-channel variance must give the uncalibrated χ₃ ball
// its nominal coverage. A β that learns the squared error summed over channels (3 × the
// per-channel variance) makes the ball √3 too wide and over-covers far outside the tolerance.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/conformal/baselines.h"
#include "core/train/losses.h"
#include "core/util/rng.h"
#include "tests/testing.h"

namespace plantnerf::train {
namespace {

// Per-channel variances of the residual groups (colour units², from σ = 0.02 to σ = 0.2).
constexpr double kVariances[] = {0.0004, 0.0025, 0.01, 0.04};

// n residual 3-vectors with i.i.d. N(0, variance) channels, as pred (the residual) and target 0.
void GaussianResiduals(Rng& rng, int n, double variance, std::vector<double>* pred,
                       std::vector<double>* target) {
  pred->resize(3 * n);
  target->assign(3 * n, 0.0);
  for (double& x : *pred) x = rng.Normal(0.0, std::sqrt(variance));
}

// Fits one β to the residuals by gradient descent on log β, using EvaluateLoss's ∂L/∂β.
double FitBeta(LossKind kind, const std::vector<double>& pred, const std::vector<double>& target) {
  LossOptions options;
  options.kind = kind;
  options.min_beta = 1e-8;
  const size_t n = pred.size() / 3;
  std::vector<double> beta(n), d_pred(3 * n), d_beta(n);
  double log_beta = std::log(0.05);
  for (int step = 0; step < 300; ++step) {
    const double b = std::exp(log_beta);
    beta.assign(n, b);
    EvaluateLoss<double>(options, pred, target, beta, d_pred, d_beta);
    double grad = 0.0;  // ∂L/∂log β, rescaled to a per-ray mean and the β-NLL weight removed
    for (double g : d_beta) grad += g;
    grad *= b;
    if (kind == LossKind::kBetaNll) grad /= std::pow(b, options.beta_nll_exponent);
    log_beta -= 0.5 * grad;
  }
  return std::exp(log_beta);
}

// Smallest and largest count k of Binomial(n, p) with P(X < lo) ≤ tail and P(X > hi) ≤ tail.
std::pair<int, int> BinomialBounds(int n, double p, double tail) {
  std::vector<double> pmf(n + 1);
  for (int k = 0; k <= n; ++k) {
    pmf[k] = std::exp(std::lgamma(n + 1.0) - std::lgamma(k + 1.0) - std::lgamma(n - k + 1.0) +
                      k * std::log(p) + (n - k) * std::log1p(-p));
  }
  int lo = 0;
  for (double below = 0.0; below + pmf[lo] <= tail; ++lo) below += pmf[lo];
  int hi = n;
  for (double above = 0.0; above + pmf[hi] <= tail; --hi) above += pmf[hi];
  return {lo, hi};
}

void CheckNominalCoverage(LossKind kind) {
  Rng rng(testing::kTestSeed);
  constexpr int kTrainPerGroup = 20000, kTestPerGroup = 1000;
  std::vector<double> fitted;
  for (double variance : kVariances) {
    std::vector<double> pred, target;
    GaussianResiduals(rng, kTrainPerGroup, variance, &pred, &target);
    const double beta = FitBeta(kind, pred, target);
    // The NLL's optimum is the per-channel variance (within the sampling error of 20 000 rays).
    EXPECT_NEAR(beta / variance, 1.0, 0.03) << "variance " << variance;
    fitted.push_back(beta);
  }
  for (double alpha : {0.05, 0.10, 0.20}) {
    const double radius_scale = conformal::UncalibratedScale(alpha);
    Rng test_rng(testing::kTestSeed + 1);
    int covered = 0, total = 0;
    for (size_t g = 0; g < fitted.size(); ++g) {
      std::vector<double> pred, target;
      GaussianResiduals(test_rng, kTestPerGroup, kVariances[g], &pred, &target);
      for (int r = 0; r < kTestPerGroup; ++r) {
        const double e = std::sqrt(pred[3 * r] * pred[3 * r] + pred[3 * r + 1] * pred[3 * r + 1] +
                                   pred[3 * r + 2] * pred[3 * r + 2]);
        covered += e <= radius_scale * std::sqrt(fitted[g]) ? 1 : 0;
        ++total;
      }
    }
    // Exact binomial tolerance (two-sided 1e-3) around the nominal 1 − α.
    const auto [lo, hi] = BinomialBounds(total, 1.0 - alpha, 5e-4);
    EXPECT_GE(covered, lo) << "alpha " << alpha << ": " << covered << " of " << total;
    EXPECT_LE(covered, hi) << "alpha " << alpha << ": " << covered << " of " << total;
  }
}

TEST(NllCoverage, NllFittedBetaGivesTheUncalibratedBallItsNominalCoverage) {
  CheckNominalCoverage(LossKind::kNll);
}

TEST(NllCoverage, BetaNllFittedBetaGivesTheUncalibratedBallItsNominalCoverage) {
  CheckNominalCoverage(LossKind::kBetaNll);
}

}  // namespace
}  // namespace plantnerf::train
