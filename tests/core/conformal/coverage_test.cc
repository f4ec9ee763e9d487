// Coverage guarantees on exchangeable synthetic scores (issue 6, acceptance 1), the plant-level
// risk-control guarantee, and the ε stability of paper Table 10.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/conformal/baselines.h"
#include "core/conformal/metrics.h"
#include "core/conformal/quantile.h"
#include "core/conformal/risk_control.h"
#include "core/conformal/scores.h"
#include "core/util/check.h"
#include "core/util/rng.h"
#include "tests/testing.h"

namespace plantnerf::conformal {
namespace {

// P(X ≤ x) for X ~ Binomial(r, p), summed exactly in log space.
double BinomialCdf(int64_t x, int64_t r, double p) {
  if (x < 0) return 0.0;
  if (x >= r) return 1.0;
  double sum = 0.0;
  for (int64_t i = 0; i <= x; ++i) {
    const double log_term = std::lgamma(r + 1.0) - std::lgamma(i + 1.0) - std::lgamma(r - i + 1.0) +
                            i * std::log(p) + (r - i) * std::log1p(-p);
    sum += std::exp(log_term);
  }
  return std::min(1.0, sum);
}

// Smallest x with P(X ≤ x) ≥ prob.
int64_t BinomialQuantile(double prob, int64_t r, double p) {
  int64_t lo = 0, hi = r;
  while (lo < hi) {
    const int64_t mid = (lo + hi) / 2;
    if (BinomialCdf(mid, r, p) >= prob)
      hi = mid;
    else
      lo = mid + 1;
  }
  return lo;
}

// Each split draws n + 1 fresh i.i.d. (hence exchangeable) continuous scores: n to calibrate, one
// to test. The test point is covered with probability exactly k/(n+1), independently across
// splits, so the number covered in R splits is Binomial(R, k/(n+1)) with k/(n+1) in
// [1−α, 1−α+1/(n+1)]. The acceptance band is the binomial 1e-6 / 1−1e-6 quantiles at the two ends
// of that range (a false failure has probability < 2e-6).
TEST(SplitConformal, MeanCoverageWithinFiniteSampleBounds) {
  constexpr int64_t kSplits = 20000;
  Rng rng(testing::kTestSeed);
  for (int64_t n : {1, 9, 19, 50, 200}) {
    for (double alpha : {0.05, 0.1, 0.2, 0.5}) {
      int64_t covered = 0;
      std::vector<float> cal(n);
      for (int64_t split = 0; split < kSplits; ++split) {
        // Heavy-tailed positive scores: |N(0,1)| / sqrt(Uniform): any continuous law works.
        for (float& s : cal)
          s = static_cast<float>(std::abs(rng.Normal()) / std::sqrt(rng.UniformDouble() + 1e-3));
        const float test =
            static_cast<float>(std::abs(rng.Normal()) / std::sqrt(rng.UniformDouble() + 1e-3));
        const ConformalQuantile q(cal);
        covered += static_cast<double>(test) <= q.Quantile(alpha) ? 1 : 0;
      }
      const double lower = 1.0 - alpha;
      const double upper = std::min(1.0, 1.0 - alpha + 1.0 / (n + 1));
      const int64_t min_count = BinomialQuantile(1e-6, kSplits, lower);
      const int64_t max_count =
          upper >= 1.0 ? kSplits : BinomialQuantile(1.0 - 1e-6, kSplits, upper);
      EXPECT_GE(covered, min_count) << "n=" << n << " alpha=" << alpha;
      EXPECT_LE(covered, max_count) << "n=" << n << " alpha=" << alpha;
      // Sharper: the exact expectation k/(n+1).
      const double exact = ConformalQuantile(cal).ExpectedCoverage(alpha);
      EXPECT_GE(covered, BinomialQuantile(1e-6, kSplits, exact)) << "n=" << n << " alpha=" << alpha;
      EXPECT_LE(covered, exact >= 1.0 ? kSplits : BinomialQuantile(1.0 - 1e-6, kSplits, exact))
          << "n=" << n << " alpha=" << alpha;
    }
  }
}

// Plants with a plant-specific error scale: rays of a plant are correlated (not exchangeable as
// rays), plants are i.i.d. CRC with n_p calibration plants must keep the expected miss fraction of
// a new plant ≤ α. The miss fraction is in [0, 1], so by Hoeffding the mean over R independent
// splits exceeds its expectation by more than sqrt(log(1e6)/(2R)) with probability < 1e-6.
TEST(PlantRiskControl, ExpectedPlantMissFractionAtMostAlpha) {
  constexpr int kSplits = 3000;
  constexpr int kRaysPerPlant = 50;
  Rng rng(testing::kTestSeed + 1);
  auto make_plant = [&](const std::string& name) {
    PlantScores p{name, {}};
    const double plant_scale = std::exp(0.5 * rng.Normal());  // shared by all rays of the plant
    for (int j = 0; j < kRaysPerPlant; ++j) {
      p.scores.push_back(static_cast<float>(plant_scale * std::abs(rng.Normal())));
    }
    return p;
  };
  for (int n_plants : {9, 19}) {
    for (double alpha : {0.1, 0.2}) {
      double total_miss = 0.0;
      int infinite = 0;
      for (int split = 0; split < kSplits; ++split) {
        std::vector<PlantScores> cal;
        for (int i = 0; i < n_plants; ++i) cal.push_back(make_plant("p" + std::to_string(i)));
        const PlantScores test = make_plant("test");
        const PlantRiskControl crc(cal);
        const double lambda = crc.Threshold(alpha);
        infinite += std::isinf(lambda) ? 1 : 0;
        // The defining inequality holds at λ̂ ...
        if (std::isfinite(lambda)) {
          EXPECT_LE(n_plants / (n_plants + 1.0) * crc.EmpiricalRisk(lambda) + 1.0 / (n_plants + 1),
                    alpha + 1e-12);
        }
        total_miss += MissFraction(test.scores, lambda);
      }
      EXPECT_EQ(infinite, 0);
      const double mean_miss = total_miss / kSplits;
      EXPECT_LE(mean_miss, alpha + std::sqrt(std::log(1e6) / (2.0 * kSplits)))
          << "n_plants=" << n_plants << " alpha=" << alpha;
      // ... and it is not vacuous: CRC is tight to within 2/(n_p+1) (Angelopoulos et al. Thm 2).
      EXPECT_GE(mean_miss,
                alpha - 2.0 / (n_plants + 1) - std::sqrt(std::log(1e6) / (2.0 * kSplits)));
    }
  }
}

TEST(PlantRiskControl, HandComputedAndInfeasible) {
  // Two plants; R̂(λ) = mean of per-plant miss fractions.
  const std::vector<PlantScores> plants = {{"a", {0.1f, 0.2f, 0.3f, 0.4f}}, {"b", {0.5f, 0.6f}}};
  const PlantRiskControl crc(plants);
  EXPECT_EQ(crc.num_plants(), 2);
  EXPECT_DOUBLE_EQ(crc.EmpiricalRisk(0.0), 1.0);
  EXPECT_DOUBLE_EQ(crc.EmpiricalRisk(0.2f), 0.5 * (0.5 + 1.0));
  EXPECT_DOUBLE_EQ(crc.EmpiricalRisk(0.45f), 0.5);
  EXPECT_DOUBLE_EQ(crc.EmpiricalRisk(0.5f), 0.25);
  EXPECT_DOUBLE_EQ(crc.EmpiricalRisk(0.6f), 0.0);
  // (2/3)R̂ + 1/3 ≤ α. α = 0.5 ⇒ R̂ ≤ 0.25 ⇒ λ̂ = 0.5. α = 0.4 ⇒ R̂ ≤ 0.1 ⇒ λ̂ = 0.6.
  EXPECT_FLOAT_EQ(crc.Threshold(0.5), 0.5f);
  EXPECT_FLOAT_EQ(crc.Threshold(0.4), 0.6f);
  // α < 1/(n_p+1) = 1/3: no finite threshold.
  EXPECT_TRUE(std::isinf(crc.Threshold(0.3)));
  EXPECT_FALSE(crc.IsFeasible(0.3));
  EXPECT_DOUBLE_EQ(crc.SmallestFeasibleAlpha(), 1.0 / 3.0);
  const std::vector<PlantScores> empty_plant = {PlantScores{"empty", {}}};
  EXPECT_THROW(PlantRiskControl{empty_plant}, UserError);
  EXPECT_TRUE(std::isinf(PlantRiskControl().Threshold(0.5)));
}

// Paper Table 10: ε ∈ [1e-8, 1e-4] does not change which calibration set yields the larger q̂,
// and U_total = 0 never divides by zero. Rays whose U is comparable to ε are where ε matters;
// typical MC-Dropout U_total is 1e-3 … 1e-1.
TEST(Epsilon, SameQuantileOrderingAcrossRange) {
  Rng rng(testing::kTestSeed + 2);
  std::vector<std::vector<float>> errors(5), u(5);
  for (int set = 0; set < 5; ++set) {
    const double scale = 0.5 + 0.25 * set;  // set i is miscalibrated by a growing factor
    for (int j = 0; j < 2000; ++j) {
      const double var = std::exp(rng.Uniform(std::log(1e-3), std::log(1e-1)));
      const float uj = j % 100 == 0 ? 0.0f : static_cast<float>(var);  // some exact zeros
      u[set].push_back(uj);
      const double sigma = std::sqrt(std::max<double>(uj, 1e-3));
      const double ex = rng.Normal(), ey = rng.Normal(), ez = rng.Normal();
      errors[set].push_back(
          static_cast<float>(scale * sigma * std::sqrt(ex * ex + ey * ey + ez * ez)));
    }
  }
  for (double alpha : {0.05, 0.1, 0.2}) {
    std::vector<int> reference_order;
    for (double eps : {1e-8, 1e-7, 1e-6, 1e-5, 1e-4}) {
      std::vector<double> q_hat;
      for (int set = 0; set < 5; ++set) {
        const std::vector<float> s = ScoresFromErrors(errors[set], u[set], eps, "set");
        for (float v : s) ASSERT_TRUE(std::isfinite(v));
        q_hat.push_back(ConformalQuantile(s).Quantile(alpha));
      }
      std::vector<int> order = {0, 1, 2, 3, 4};
      std::sort(order.begin(), order.end(), [&](int a, int b) { return q_hat[a] < q_hat[b]; });
      if (reference_order.empty()) reference_order = order;
      EXPECT_EQ(order, reference_order) << "eps=" << eps << " alpha=" << alpha;
    }
    EXPECT_EQ(reference_order, (std::vector<int>{0, 1, 2, 3, 4}));
  }
}

}  // namespace
}  // namespace plantnerf::conformal
