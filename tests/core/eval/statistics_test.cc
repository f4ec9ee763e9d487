// Bootstrap intervals and the Wilcoxon signed-rank test against textbook values.
#include "core/eval/statistics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "core/util/check.h"
#include "core/util/rng.h"
#include "tests/testing.h"

namespace plantnerf::eval {
namespace {

TEST(Bootstrap, ContainsTheMeanAndShrinksWithN) {
  Rng rng(testing::kTestSeed);
  double previous_width = 1e9;
  for (int n : {10, 40, 160, 640}) {
    std::vector<double> v(n);
    for (double& x : v) x = 28.0 + 0.6 * rng.Normal();
    const BootstrapInterval ci = BootstrapMeanCi(v);
    const double mean = std::accumulate(v.begin(), v.end(), 0.0) / n;
    EXPECT_DOUBLE_EQ(ci.estimate, mean);
    EXPECT_LT(ci.lower, mean);
    EXPECT_GT(ci.upper, mean);
    // Width ≈ 2·1.96·0.6/sqrt(n): halves when n quadruples.
    const double width = ci.upper - ci.lower;
    EXPECT_NEAR(width, 2 * 1.96 * 0.6 / std::sqrt(n), 0.35 * 2 * 1.96 * 0.6 / std::sqrt(n));
    EXPECT_LT(width, previous_width);
    previous_width = width;
  }
  // Deterministic for a seed; one value gives a zero-width interval; none is an error.
  const std::vector<double> v = {1, 2, 3, 4, 5};
  EXPECT_EQ(BootstrapMeanCi(v).lower, BootstrapMeanCi(v).lower);
  const std::vector<double> one = {3.0};
  EXPECT_EQ(BootstrapMeanCi(one).lower, 3.0);
  EXPECT_EQ(BootstrapMeanCi(one).upper, 3.0);
  EXPECT_THROW(BootstrapMeanCi(std::vector<double>{}), UserError);
  std::string error;
  EXPECT_TRUE(BootstrapOptions().IsValid(&error)) << error;
}

// Brute force over all 2^n sign assignments with the midranks of |d| (the definition).
double BruteForceTwoSided(const std::vector<double>& d) {
  std::vector<double> nz;
  for (double x : d)
    if (x != 0) nz.push_back(x);
  const int n = static_cast<int>(nz.size());
  std::vector<double> rank(n);
  for (int i = 0; i < n; ++i) {
    int less = 0, equal = 0;
    for (int j = 0; j < n; ++j) {
      less += std::abs(nz[j]) < std::abs(nz[i]);
      equal += std::abs(nz[j]) == std::abs(nz[i]);
    }
    rank[i] = less + (equal + 1) / 2.0;
  }
  double w = 0;
  for (int i = 0; i < n; ++i)
    if (nz[i] > 0) w += rank[i];
  int le = 0, ge = 0;
  for (int mask = 0; mask < (1 << n); ++mask) {
    double s = 0;
    for (int i = 0; i < n; ++i)
      if (mask & (1 << i)) s += rank[i];
    le += s <= w + 1e-9;
    ge += s >= w - 1e-9;
  }
  return std::min(1.0, 2.0 * std::min(le, ge) / static_cast<double>(1 << n));
}

TEST(Wilcoxon, ExactSmallSamples) {
  // All n differences positive: p = 2/2^n two-sided, 1/2^n one-sided.
  const std::vector<double> six = {1, 2, 3, 4, 5, 6}, zeros(6, 0.0);
  WilcoxonResult r = WilcoxonSignedRank(six, zeros);
  EXPECT_TRUE(r.exact);
  EXPECT_EQ(r.w_plus, 21);
  EXPECT_EQ(r.statistic, 0);
  EXPECT_DOUBLE_EQ(r.p_value, 2.0 / 64);
  EXPECT_DOUBLE_EQ(WilcoxonSignedRank(six, zeros, {.alternative = Alternative::kGreater}).p_value,
                   1.0 / 64);
  EXPECT_DOUBLE_EQ(WilcoxonSignedRank(six, zeros, {.alternative = Alternative::kLess}).p_value,
                   1.0);
  const std::vector<double> five = {1, 2, 3, 4, 5};
  EXPECT_DOUBLE_EQ(WilcoxonSignedRank(five, std::vector<double>(5, 0.0)).p_value, 2.0 / 32);
}

TEST(Wilcoxon, TextbookCriticalValues) {
  // Two-sided α = 0.05 critical values of T (reject when T ≤ value), standard tables.
  const std::vector<std::pair<int, int>> table = {{6, 0},   {7, 2},   {8, 3},   {9, 5},
                                                  {10, 8},  {11, 10}, {12, 13}, {13, 17},
                                                  {14, 21}, {15, 25}, {20, 52}};
  for (const auto& [n, critical] : table) {
    for (int t : {critical, critical + 1}) {
      // |d| = 1..n; negative signs on ranks summing to t (greedy from the largest).
      std::vector<double> d(n);
      for (int i = 0; i < n; ++i) d[i] = i + 1;
      int left = t;
      for (int rank = n; rank >= 1 && left > 0; --rank) {
        if (rank <= left) {
          d[rank - 1] = -d[rank - 1];
          left -= rank;
        }
      }
      ASSERT_EQ(left, 0);
      const WilcoxonResult r = WilcoxonSignedRank(d, std::vector<double>(n, 0.0));
      ASSERT_EQ(r.statistic, t);
      if (t == critical)
        EXPECT_LE(r.p_value, 0.05) << "n=" << n << " T=" << t;
      else
        EXPECT_GT(r.p_value, 0.05) << "n=" << n << " T=" << t;
    }
  }
}

TEST(Wilcoxon, TiesAndZerosAgainstBruteForce) {
  // The classic ten-pair example (a zero difference and a tie in |d|): n = 9, W+ = 27, W− = 18.
  const std::vector<double> x = {125, 115, 130, 140, 140, 115, 140, 125, 140, 135};
  const std::vector<double> y = {110, 122, 125, 120, 140, 124, 123, 137, 135, 145};
  const WilcoxonResult r = WilcoxonSignedRank(x, y);
  EXPECT_EQ(r.n, 9);
  EXPECT_EQ(r.num_zeros, 1);
  EXPECT_EQ(r.w_plus, 27);
  EXPECT_EQ(r.w_minus, 18);
  std::vector<double> d(10);
  for (int i = 0; i < 10; ++i) d[i] = x[i] - y[i];
  EXPECT_NEAR(r.p_value, BruteForceTwoSided(d), 1e-12);
  EXPECT_GT(r.p_value, 0.5);  // far from significant, as the textbook concludes
  Rng rng(testing::kTestSeed);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<double> a(12), b(12, 0.0);
    for (double& v : a) v = std::round(2.0 * rng.Normal() + 0.5);  // integer: many ties, zeros
    double zeros = 0;
    for (double v : a) zeros += v == 0;
    if (zeros == 12) continue;
    EXPECT_NEAR(WilcoxonSignedRank(a, b).p_value, BruteForceTwoSided(a), 1e-12);
  }
}

TEST(Wilcoxon, NormalApproximationWithTieCorrection) {
  // n = 60 tie-free: the approximation agrees with the exact distribution.
  std::vector<double> d(60);
  for (int i = 0; i < 60; ++i) d[i] = (i % 3 == 0 ? -1.0 : 1.0) * (i + 1);
  const std::vector<double> zero(60, 0.0);
  const WilcoxonResult exact = WilcoxonSignedRank(d, zero, {.exact_max_n = 100});
  const WilcoxonResult approx = WilcoxonSignedRank(d, zero, {.exact_max_n = 0});
  EXPECT_TRUE(exact.exact);
  EXPECT_FALSE(approx.exact);
  EXPECT_NEAR(approx.p_value, exact.p_value, 0.005);
  // All |d| tied (one group of 60), 40 positive: Var = 60·61·121/24 − (60³ − 60)/48.
  std::vector<double> tied(60);
  for (int i = 0; i < 60; ++i) tied[i] = i < 40 ? 1.0 : -1.0;
  const WilcoxonResult t = WilcoxonSignedRank(tied, zero, {.exact_max_n = 0});
  const double var = 60.0 * 61 * 121 / 24 - (60.0 * 60 * 60 - 60) / 48;
  EXPECT_DOUBLE_EQ(t.w_plus, 40 * 30.5);
  EXPECT_NEAR(t.z, (1220 - 915) / std::sqrt(var), 1e-12);
  EXPECT_NEAR(t.p_value, 2 * (1 - NormalCdf((1220 - 915 - 0.5) / std::sqrt(var))), 1e-12);
  EXPECT_THROW(WilcoxonSignedRank(d, std::vector<double>(3, 0.0)), UserError);
  EXPECT_EQ(WilcoxonSignedRank(zero, zero).p_value, 1.0);
}

TEST(Holm, HandComputedFamily) {
  // m = 4, sorted 0.01, 0.02, 0.03, 0.5 → 4·0.01 = 0.04, 3·0.02 = 0.06, 2·0.03 = 0.06,
  // 1·0.5 = 0.5 (already monotone); returned in input order.
  const std::vector<double> p = {0.03, 0.5, 0.01, 0.02};
  const AdjustedPValues a = HolmAdjust(p);
  EXPECT_EQ(a.raw, p);
  ASSERT_EQ(a.adjusted.size(), 4u);
  EXPECT_DOUBLE_EQ(a.adjusted[0], 0.06);
  EXPECT_DOUBLE_EQ(a.adjusted[1], 0.5);
  EXPECT_DOUBLE_EQ(a.adjusted[2], 0.04);
  EXPECT_DOUBLE_EQ(a.adjusted[3], 0.06);
}

TEST(Holm, StepDownMaximumCapAndEdges) {
  // Sorted 0.01, 0.04, 0.045: 0.03, 0.08, 0.045 → the max keeps the last at 0.08; 3·0.4 caps at 1.
  const AdjustedPValues a = HolmAdjust(std::vector<double>{0.045, 0.01, 0.04});
  EXPECT_DOUBLE_EQ(a.adjusted[0], 0.08);
  EXPECT_DOUBLE_EQ(a.adjusted[1], 0.03);
  EXPECT_DOUBLE_EQ(a.adjusted[2], 0.08);
  EXPECT_DOUBLE_EQ(HolmAdjust(std::vector<double>{0.4, 0.9, 0.5}).adjusted[0], 1.0);
  EXPECT_DOUBLE_EQ(HolmAdjust(std::vector<double>{0.2}).adjusted[0], 0.2);  // m = 1: unchanged
  EXPECT_TRUE(HolmAdjust(std::vector<double>{}).adjusted.empty());
  EXPECT_THROW(HolmAdjust(std::vector<double>{0.1, 1.5}), UserError);
  EXPECT_THROW(HolmAdjust(std::vector<double>{std::nan("")}), UserError);
}

TEST(Holm, ControlsTheFamilyWiseErrorUnderTheNull) {
  // 10 true nulls with uniform p: P(any adjusted ≤ 0.05) ≤ 0.05 (Bonferroni-like bound).
  Rng rng(testing::kTestSeed + 9);
  int any = 0;
  const int trials = 4000;
  for (int t = 0; t < trials; ++t) {
    std::vector<double> p(10);
    for (double& x : p) x = rng.UniformDouble();
    const AdjustedPValues a = HolmAdjust(p);
    any += *std::min_element(a.adjusted.begin(), a.adjusted.end()) <= 0.05 ? 1 : 0;
  }
  // Expected rate 1 − 0.995^10 ≈ 0.0489; binomial s.d. 0.0034, so < 0.05 + 3 s.d.
  EXPECT_LT(static_cast<double>(any) / trials, 0.0603);
}

}  // namespace
}  // namespace plantnerf::eval
