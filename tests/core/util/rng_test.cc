#include "core/util/rng.h"

#include "core/util/check.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "tests/testing.h"

namespace plantnerf {
namespace {

TEST(Rng, SameSeedSameSequenceDifferentSeedDifferent) {
  Rng a(testing::kTestSeed), b(testing::kTestSeed), c(testing::kTestSeed + 1);
  bool any_diff = false;
  for (int i = 0; i < 1000; ++i) {
    const uint32_t x = a.NextU32();
    EXPECT_EQ(x, b.NextU32());
    any_diff |= (x != c.NextU32());
  }
  EXPECT_TRUE(any_diff);
}

TEST(Rng, KnownFirstOutputsArePinned) {
  // PCG32 reference: seed 42, stream 54 gives 0xa15c02b7 as the first output (pcg32-demo).
  Rng r(42, 54);
  EXPECT_EQ(r.NextU32(), 0xa15c02b7u);
  EXPECT_EQ(r.NextU32(), 0x7b47f409u);
}

TEST(Rng, UniformMomentsAndRange) {
  Rng r(testing::kTestSeed);
  const int n = 200000;
  double sum = 0, sum2 = 0;
  for (int i = 0; i < n; ++i) {
    const float u = r.Uniform();
    ASSERT_GE(u, 0.0f);
    ASSERT_LT(u, 1.0f);
    sum += u;
    sum2 += u * u;
  }
  const double mean = sum / n, var = sum2 / n - mean * mean;
  EXPECT_NEAR(mean, 0.5, 5 * std::sqrt(1.0 / 12 / n));
  EXPECT_NEAR(var, 1.0 / 12, 0.002);
}

TEST(Rng, NormalMoments) {
  Rng r(testing::kTestSeed);
  const int n = 200000;
  double sum = 0, sum2 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = r.Normal();
    sum += x;
    sum2 += x * x;
  }
  EXPECT_NEAR(sum / n, 0.0, 5.0 / std::sqrt(n));
  EXPECT_NEAR(sum2 / n, 1.0, 0.02);
}

TEST(Rng, UniformIntIsUnbiased) {
  // Chi-square over 7 buckets; 99.9 % critical value for 6 d.o.f. is 22.46.
  Rng r(testing::kTestSeed);
  std::vector<int> counts(7, 0);
  const int n = 70000;
  for (int i = 0; i < n; ++i) ++counts[r.UniformInt(7)];
  double chi2 = 0;
  for (int c : counts) chi2 += (c - n / 7.0) * (c - n / 7.0) / (n / 7.0);
  EXPECT_LT(chi2, 22.46);
  EXPECT_THROW(r.UniformInt(0), InvariantError);
}

TEST(Rng, StateRoundTripResumesExactly) {
  Rng a(7);
  a.Normal();  // leaves a cached normal
  const Rng::State s = a.GetState();
  std::vector<double> expected;
  for (int i = 0; i < 10; ++i) expected.push_back(a.Normal());
  Rng b(999);
  b.SetState(s);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(b.Normal(), expected[i]);
}

TEST(Rng, ForkAndDeriveSeedGiveDistinctStreams) {
  Rng a(1);
  Rng f = a.Fork();
  EXPECT_NE(a.NextU32(), f.NextU32());
  EXPECT_NE(DeriveSeed(1, 0), DeriveSeed(1, 1));
  EXPECT_EQ(DeriveSeed(5, 3), DeriveSeed(5, 3));
}

}  // namespace
}  // namespace plantnerf
