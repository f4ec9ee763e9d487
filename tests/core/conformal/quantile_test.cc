// Exact tests of the conformal rank and quantile (issue 6, acceptance 1).
#include "core/conformal/quantile.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "core/conformal/scores.h"
#include "core/util/check.h"

namespace plantnerf::conformal {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(ConformalRank, HandComputed) {
  // k = ceil((n+1)(1-alpha)).
  EXPECT_EQ(ConformalRank(9, 0.1), 9);     // 10·0.9 = 9 exactly: not bumped to 10
  EXPECT_EQ(ConformalRank(19, 0.05), 19);  // 20·0.95 = 19
  EXPECT_EQ(ConformalRank(10, 0.1), 10);   // 11·0.9 = 9.9 → 10
  EXPECT_EQ(ConformalRank(99, 0.1), 90);   // 100·0.9 = 90
  EXPECT_EQ(ConformalRank(100, 0.1), 91);  // 101·0.9 = 90.9 → 91
  EXPECT_EQ(ConformalRank(4, 0.5), 3);     // 5·0.5 = 2.5 → 3
  EXPECT_EQ(ConformalRank(3, 0.5), 2);     // 4·0.5 = 2
  EXPECT_EQ(ConformalRank(999, 0.15), 850);
  EXPECT_EQ(ConformalRank(999, 0.2), 800);
  // α computed with rounding error (1 − 0.9 = 0.09999999999999998) still counts as 0.1.
  EXPECT_EQ(ConformalRank(9, 1.0 - 0.9), 9);
  EXPECT_EQ(ConformalRank(99, 0.07 * 1.0), 93);  // 100·0.93 = 93
}

TEST(ConformalRank, MatchesCeilFormulaAwayFromIntegers) {
  for (int64_t n = 0; n < 300; ++n) {
    for (int a = 1; a < 1000; a += 7) {
      const double alpha = a / 1000.0 + 3e-7;  // never within the tolerance of an integer product
      const double t = (n + 1) * (1.0 - alpha);
      const int64_t expected = std::max<int64_t>(1, static_cast<int64_t>(std::ceil(t)));
      ASSERT_EQ(ConformalRank(n, alpha), expected) << "n=" << n << " alpha=" << alpha;
    }
  }
}

TEST(ConformalQuantile, HandComputedCases) {
  const ConformalQuantile q({0.5f, 0.1f, 0.4f, 0.2f, 0.3f, 0.9f, 0.6f, 0.8f, 0.7f});  // n = 9
  ASSERT_EQ(q.n(), 9);
  EXPECT_FLOAT_EQ(q.Quantile(0.1), 0.9f);   // k = 9
  EXPECT_FLOAT_EQ(q.Quantile(0.2), 0.8f);   // k = 8
  EXPECT_FLOAT_EQ(q.Quantile(0.5), 0.5f);   // k = 5
  EXPECT_FLOAT_EQ(q.Quantile(0.15), 0.9f);  // 10·0.85 = 8.5 → 9
  EXPECT_EQ(q.Quantile(0.05), kInf);        // k = ceil(9.5) = 10 > 9
  EXPECT_FALSE(q.IsFinite(0.05));
  EXPECT_TRUE(q.IsFinite(0.1));
  EXPECT_DOUBLE_EQ(q.SmallestAlphaWithFiniteQuantile(), 0.1);
  EXPECT_DOUBLE_EQ(q.ExpectedCoverage(0.2), 0.8);
  EXPECT_DOUBLE_EQ(q.ExpectedCoverage(0.15), 0.9);
  EXPECT_DOUBLE_EQ(q.ExpectedCoverage(0.05), 1.0);
}

TEST(ConformalQuantile, Ties) {
  const ConformalQuantile q({1.0f, 1.0f, 1.0f, 2.0f, 2.0f});  // n = 5
  EXPECT_FLOAT_EQ(q.Quantile(0.5), 1.0f);                     // k = 3
  EXPECT_FLOAT_EQ(q.Quantile(0.4), 2.0f);                     // k = ceil(3.6) = 4
  EXPECT_FLOAT_EQ(q.Quantile(0.2), 2.0f);                     // k = ceil(4.8) = 5
  EXPECT_EQ(q.Quantile(0.1), kInf);                           // k = ceil(5.4) = 6 > 5
  const ConformalQuantile all_zero(std::vector<float>(10, 0.0f));
  EXPECT_EQ(all_zero.Quantile(0.1), 0.0);
}

TEST(ConformalQuantile, SingleScore) {
  const ConformalQuantile q({0.3f});
  EXPECT_FLOAT_EQ(q.Quantile(0.5), 0.3f);   // k = ceil(2·0.5) = 1
  EXPECT_FLOAT_EQ(q.Quantile(0.75), 0.3f);  // k = 1
  EXPECT_EQ(q.Quantile(0.49), kInf);        // k = ceil(1.02) = 2 > 1
}

TEST(ConformalQuantile, NoScoresIsAlwaysInfinite) {
  const ConformalQuantile q;
  EXPECT_EQ(q.n(), 0);
  EXPECT_EQ(q.Quantile(0.5), kInf);
  EXPECT_EQ(q.Quantile(0.999), kInf);
}

TEST(ConformalQuantile, AlphaLimits) {
  const ConformalQuantile q({0.4f, 0.1f, 0.3f, 0.2f});
  EXPECT_EQ(q.Quantile(1e-9), kInf);               // α → 0: k = n+1
  EXPECT_FLOAT_EQ(q.Quantile(1.0 - 1e-9), 0.1f);   // α → 1: the smallest score
  EXPECT_FLOAT_EQ(q.Quantile(1.0 - 1e-13), 0.1f);  // within the tolerance of 1: clamped to k = 1
  EXPECT_THROW(q.Quantile(0.0), UserError);
  EXPECT_THROW(q.Quantile(1.0), UserError);
  EXPECT_THROW(q.Quantile(-0.1), UserError);
  EXPECT_THROW(q.Quantile(std::nan("")), UserError);
}

TEST(ConformalQuantile, RejectsInvalidScoresWithClearError) {
  try {
    ConformalQuantile q({0.1f, std::nanf(""), 0.2f}, "plantA/maps/residuals.bin");
    FAIL() << "NaN score accepted";
  } catch (const UserError& e) {
    EXPECT_EQ(e.where(), "plantA/maps/residuals.bin");
    EXPECT_NE(std::string(e.what()).find("score 1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ConformalQuantile({0.1f, -0.5f}), UserError);
  EXPECT_THROW(ConformalQuantile({std::numeric_limits<float>::infinity()}), UserError);
  EXPECT_THROW(ConformalQuantile::FromSorted({0.2f, 0.1f}, "scores.bin"), UserError);
  EXPECT_NO_THROW(ConformalQuantile::FromSorted({0.1f, 0.1f, 0.2f}, "scores.bin"));
}

TEST(Scores, Equation6) {
  const std::vector<float> pred = {0.5f, 0.5f, 0.5f, 0.0f, 0.0f, 0.0f};
  const std::vector<float> truth = {0.8f, 0.9f, 0.5f, 0.0f, 0.0f, 0.0f};
  const std::vector<float> u = {0.04f, 0.0f};
  const std::vector<float> s = ComputeScores(pred, truth, u, 1e-6, "test");
  ASSERT_EQ(s.size(), 2u);
  EXPECT_NEAR(s[0], 0.5 / std::sqrt(0.04 + 1e-6), 1e-5);  // ‖(0.3, 0.4, 0)‖ = 0.5
  EXPECT_EQ(s[1], 0.0f);                                  // 0 / sqrt(0 + ε): no 0/0
}

TEST(Scores, ZeroUncertaintyNeverDividesByZero) {
  const std::vector<float> pred = {0.2f, 0.2f, 0.2f};
  const std::vector<float> truth = {0.3f, 0.2f, 0.2f};
  for (double eps : {1e-8, 1e-6, 1e-4}) {
    const std::vector<float> s = ComputeScores(pred, truth, std::vector<float>{0.0f}, eps, "t");
    EXPECT_TRUE(std::isfinite(s[0]));
    EXPECT_NEAR(s[0], 0.1 / std::sqrt(eps), 1e-3 / std::sqrt(eps));
  }
  EXPECT_THROW(ComputeScores(pred, truth, std::vector<float>{0.0f}, 0.0, "t"), UserError);
}

TEST(Scores, RejectsBadInput) {
  const std::vector<float> rgb = {0.1f, 0.2f, 0.3f};
  EXPECT_THROW(ComputeScores(rgb, rgb, std::vector<float>{-1.0f}, 1e-6, "t"), UserError);
  EXPECT_THROW(ComputeScores(rgb, rgb, std::vector<float>{std::nanf("")}, 1e-6, "t"), UserError);
  EXPECT_THROW(ComputeScores(rgb, rgb, std::vector<float>{0.1f, 0.1f}, 1e-6, "t"), UserError);
  const std::vector<float> bad = {0.1f, std::nanf(""), 0.3f};
  EXPECT_THROW(ComputeScores(bad, rgb, std::vector<float>{0.1f}, 1e-6, "t"), UserError);
  EXPECT_THROW(ComputeScores(std::vector<float>{0.1f, 0.2f}, std::vector<float>{0.1f, 0.2f},
                             std::vector<float>{0.1f}, 1e-6, "t"),
               UserError);
}

TEST(Scores, UncertaintySourceNamesRoundTrip) {
  for (UncertaintySource s :
       {UncertaintySource::kTotal, UncertaintySource::kAleatoric, UncertaintySource::kEpistemic}) {
    EXPECT_EQ(ParseUncertaintySource(UncertaintySourceName(s), "x"), s);
  }
  EXPECT_THROW(ParseUncertaintySource("both", "x"), UserError);
}

}  // namespace
}  // namespace plantnerf::conformal
