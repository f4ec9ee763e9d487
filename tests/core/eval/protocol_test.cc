// The evaluation protocol (core/eval/protocol.h) on fake plants with known residual
// distributions: folds partition the plants, conformal coverage on exchangeable scores is within
// the binomial tolerance of 1 − α, the uncalibrated baseline misses, bootstrap intervals contain
// their means, groupings and tables come out, and bad benchmarks give clear errors.
#include "core/eval/protocol.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>

#include "core/eval/protocol_tables.h"
#include "core/util/check.h"
#include "tests/core/eval/fake_benchmark.h"
#include "tests/testing.h"

namespace plantnerf::eval {
namespace {

// Smallest k with P(Binomial(n, p) ≤ k) ≥ q, by summing the pmf in log space (exact up to
// floating point).
int BinomialQuantile(int n, double p, double q) {
  double cdf = 0.0;
  for (int k = 0; k <= n; ++k) {
    const double log_pmf = std::lgamma(n + 1.0) - std::lgamma(k + 1.0) - std::lgamma(n - k + 1.0) +
                           k * std::log(p) + (n - k) * std::log1p(-p);
    cdf += std::exp(log_pmf);
    if (cdf >= q) return k;
  }
  return n;
}

TEST(AssignFolds, IsABalancedDeterministicPartition) {
  for (int n : {1, 2, 5, 10, 12, 13}) {
    for (int k : {2, 3, 5, 20}) {
      const std::vector<int> fold = AssignFolds(n, k, 7);
      ASSERT_EQ(static_cast<int>(fold.size()), n);
      const int used = std::min(k, n);
      std::vector<int> sizes(used, 0);
      for (int f : fold) {
        ASSERT_GE(f, 0);
        ASSERT_LT(f, used);
        ++sizes[f];
      }
      const auto [lo, hi] = std::minmax_element(sizes.begin(), sizes.end());
      EXPECT_LE(*hi - *lo, 1) << "n=" << n << " k=" << k;
      EXPECT_GE(*lo, 1);
      EXPECT_EQ(AssignFolds(n, k, 7), fold);
    }
  }
  // A different seed gives a different assignment (12 plants, 5 folds).
  EXPECT_NE(AssignFolds(12, 5, 1), AssignFolds(12, 5, 2));
}

TEST(Protocol, ConformalCoverageOnExchangeableScoresIsNominal) {
  testing::TempDir dir;
  const int plants = 10, rays = 2000;
  testing::WriteFakeBenchmark(dir.path(), plants, rays);
  ProtocolOptions options;
  options.folds = 5;
  options.bootstrap.resamples = 500;
  options.compute_ssim = false;
  const ProtocolResult r = RunProtocol(LoadBenchmark(dir.path()), options);
  ASSERT_EQ(r.folds_used, 5);
  ASSERT_EQ(r.plants.size(), 10u);
  // Two configurations (n_frames 15 / 30) of 5 base plants; folds by base plant, so each fold
  // holds one base plant in both configurations: every plant is tested exactly once, 2 per fold.
  std::vector<int> per_fold(5, 0);
  for (const PlantResult& p : r.plants) {
    ASSERT_GE(p.fold, 0);
    ++per_fold[p.fold];
    EXPECT_EQ(p.rays, rays);
    EXPECT_FALSE(p.methods.empty());
  }
  EXPECT_EQ(per_fold, std::vector<int>(5, 2));
  for (const PlantResult& p : r.plants) {
    for (const PlantResult& q : r.plants) {
      if (p.base == q.base) {
        EXPECT_EQ(p.fold, q.fold) << p.name << " " << q.name;
      }
    }
  }
  EXPECT_EQ(r.configs.size(), 2u);
  EXPECT_EQ(r.reference_config, "n_frames=30 preset=fast");
  const int ref_plants = plants / 2;
  const int conf = r.MethodIndex("conformal"), mc = r.MethodIndex("mc_dropout");
  ASSERT_GE(conf, 0);
  ASSERT_GE(mc, 0);
  // Method summaries: the reference configuration (5 plants), each calibrated on the other 4.
  const int n_test = ref_plants * rays, n_cal = (ref_plants - 1) * rays;
  for (size_t a = 0; a < options.alphas.size(); ++a) {
    const double alpha = options.alphas[a];
    const MethodAlphaSummary& s = r.methods[conf].at_alpha[a];
    // Test coverage given q̂ is Binomial(n_test, ≈1−α); q̂ from n_cal rays adds a Beta spread of
    // the same order, so the two-sided 1e-4 binomial half-width is inflated by
    // sqrt(1 + n_test / n_cal); plus the 1/(n_cal+1) of the finite-sample bound.
    const int lo = BinomialQuantile(n_test, 1 - alpha, 0.5e-4);
    const int hi = BinomialQuantile(n_test, 1 - alpha, 1 - 0.5e-4);
    const double half = 0.5 * (hi - lo) / n_test * std::sqrt(1.0 + double(n_test) / n_cal);
    EXPECT_NEAR(s.pooled_coverage, 1 - alpha, half + 1.0 / (n_cal + 1)) << "alpha " << alpha;
    // The uncalibrated Gaussian interval uses σ² = U_total (per-channel variances) while the
    // errors are 2·sqrt(U_total)·χ₃ — far below nominal.
    EXPECT_LT(r.methods[mc].at_alpha[a].pooled_coverage, 1 - alpha - 0.3);
    // Bootstrap interval of the per-plant mean contains it; estimate = plain mean.
    double mean = 0.0;
    for (const PlantResult& p : r.plants) {
      if (p.config == r.reference_config) mean += p.methods[conf].coverage[a] / ref_plants;
    }
    EXPECT_NEAR(s.coverage.mean.estimate, mean, 1e-12);
    EXPECT_LE(s.coverage.mean.lower, mean);
    EXPECT_GE(s.coverage.mean.upper, mean);
    EXPECT_LT(s.coverage.mean.lower, s.coverage.mean.upper);
    EXPECT_LE(s.coverage.min, s.coverage.mean.lower);
    // Every one of the 5 plants is closer to nominal than MC-Dropout: exact two-sided p = 2/32.
    EXPECT_EQ(s.vs_uncalibrated.n, ref_plants);
    EXPECT_TRUE(s.vs_uncalibrated.exact);
    EXPECT_NEAR(s.vs_uncalibrated.p_value, 2.0 / 32.0, 1e-12);
  }
  // Reliability: the conformal curve sits near the diagonal, ECE small; MC-Dropout's is large.
  EXPECT_LT(r.methods[conf].ece.mean.estimate, 0.03);
  EXPECT_GT(r.methods[mc].ece.mean.estimate, 0.2);
  // AUSE curves exist and are ≥ 0.
  EXPECT_EQ(r.mean_sparsification_total.fraction_removed.size(), 100u);
  EXPECT_GE(r.mean_sparsification_total.ause, 0.0);

  // Groupings: n_frames 15 vs 30 (numeric order), 5 plants each; preset has one value → none.
  ASSERT_EQ(r.groupings.size(), 1u);
  const Grouping& g = r.groupings[0];
  EXPECT_EQ(g.field, "n_frames");
  EXPECT_EQ(g.reference_value, "30");
  ASSERT_EQ(g.rows.size(), 2u);
  EXPECT_EQ(g.rows[0].value, "15");
  EXPECT_EQ(g.rows[0].plants, 5);
  EXPECT_FALSE(g.rows[0].reference);
  EXPECT_TRUE(g.rows[1].reference);
  EXPECT_NEAR(g.rows[0].psnr.mean.estimate, 26.0 + 0.1 * (0 + 2 + 4 + 6 + 8) / 5, 1e-9);
  EXPECT_NEAR(g.rows[1].psnr.mean.estimate, 29.0 + 0.1 * (1 + 3 + 5 + 7 + 9) / 5, 1e-9);
  // Paired by base plant: plant 2b (N = 15) − plant 2b+1 (N = 30) = −3.1 dB for every b, so the
  // signed-rank test has all 5 differences negative: exact two-sided p = 2/32.
  const PairedComparison& dp = g.rows[0].psnr_vs_reference;
  EXPECT_EQ(dp.pairs, 5);
  EXPECT_NEAR(dp.difference.mean.estimate, -3.1, 1e-9);
  EXPECT_EQ(dp.wilcoxon.w_plus, 0.0);
  EXPECT_NEAR(dp.wilcoxon.p_value, 2.0 / 32.0, 1e-12);
  EXPECT_EQ(g.rows[0].coverage_vs_reference.pairs, 5);
  // Both configurations are calibrated to nominal: the coverage difference is near 0.
  EXPECT_NEAR(g.rows[0].coverage_vs_reference.difference.mean.estimate, 0.0, 0.03);
  EXPECT_EQ(g.rows[1].psnr_vs_reference.pairs, 0);  // the reference row itself

  // JSON round trip has every plant and method.
  const Json j = r.ToJson();
  EXPECT_EQ(j["plants"].size(), 10u);
  EXPECT_EQ(j["methods"].size(), r.methods.size());

  // Tables: all seven paper tables; Table 6 has the two N rows, Table 10 and 11 say why not.
  const auto tables = ProtocolTables(r);
  std::set<std::string> ids;
  for (const auto& t : tables) ids.insert(t.id);
  for (const char* id : {"table3", "table5", "table6", "table7", "table9", "table10", "table11"}) {
    EXPECT_TRUE(ids.count(id)) << id;
  }
  for (const auto& t : tables) {
    if (t.id == "table6") {
      ASSERT_EQ(t.rows.size(), 2u);
      const std::string& dpsnr = t.rows[0][t.rows[0].size() - 2];  // Δ PSNR, Wilcoxon
      EXPECT_NE(dpsnr.find("-3.10"), std::string::npos) << dpsnr;
      EXPECT_NE(dpsnr.find("p = 0.062"), std::string::npos) << dpsnr;
      EXPECT_EQ(t.rows[1].back(), "ref");
    }
    if (t.id == "table5") {
      EXPECT_EQ(t.rows.size(), r.methods.size());
    }
    if (t.id == "table11" || t.id == "table10") {
      EXPECT_TRUE(t.rows.empty());
      ASSERT_FALSE(t.notes.empty());
      EXPECT_NE(t.notes.front().find("No data"), std::string::npos) << t.notes.front();
    }
  }
  const std::string md = TablesMarkdown(r, tables, "plantnerf eval X -o Y");
  EXPECT_NE(md.find("plantnerf eval X -o Y"), std::string::npos);
  EXPECT_NE(md.find("| conformal |"), std::string::npos);
}

TEST(Protocol, FewPlantsAreReportedNotFatal) {
  testing::TempDir dir;
  testing::WriteFakeBenchmark(dir.path(), 1, 200);
  ProtocolOptions options;
  options.bootstrap.resamples = 200;
  const ProtocolResult r = RunProtocol(LoadBenchmark(dir.path()), options);
  EXPECT_TRUE(r.methods.empty());
  EXPECT_EQ(r.folds_used, 0);
  EXPECT_EQ(r.psnr.n, 1);
  ASSERT_FALSE(r.notes.empty());
  const auto tables = ProtocolTables(r);
  for (const auto& t : tables) {
    if (t.id == "table5") {
      EXPECT_TRUE(t.rows.empty());
      EXPECT_NE(t.notes.front().find("fewer than 2 plants"), std::string::npos);
    }
  }
  // Three base plants (6 plants in 2 configurations), five folds asked: three folds
  // (leave-one-base-out), with a note.
  testing::TempDir dir3;
  testing::WriteFakeBenchmark(dir3.path(), 6, 200);
  const ProtocolResult r3 = RunProtocol(LoadBenchmark(dir3.path()), options);
  EXPECT_EQ(r3.folds_used, 3);
  EXPECT_FALSE(r3.methods.empty());
  bool noted = false;
  for (const auto& n : r3.notes) noted = noted || n.find("3 folds instead of 5") != std::string::npos;
  EXPECT_TRUE(noted);
}

TEST(LoadBenchmark, ClearErrors) {
  testing::TempDir dir;
  try {
    LoadBenchmark(dir / "nope");
    FAIL() << "no error for a missing folder";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("nope"), std::string::npos) << e.what();
  }
  try {
    LoadBenchmark(dir.path());
    FAIL() << "no error for an empty folder";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("empty benchmark"), std::string::npos) << e.what();
  }
  WriteJsonFile(dir / "manifest.json", {{"plants", 3}});
  try {
    LoadBenchmark(dir.path());
    FAIL() << "no error for a bad manifest";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("plants"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("manifest.json"), std::string::npos) << e.what();
  }
  WriteJsonFile(dir / "manifest.json", {{"plants", Json::array({{{"role", "test"}}})}});
  EXPECT_THROW(LoadBenchmark(dir.path()), UserError);
  // Without a manifest, plant projects are found by their folders; a plain folder is ignored.
  std::filesystem::remove(dir / "manifest.json");
  testing::FakePlantSpec spec;
  spec.name = "b_plant";
  spec.rays = 50;
  testing::WriteFakePlant(dir.path(), spec);
  spec.name = "a_plant";
  testing::WriteFakePlant(dir.path(), spec);
  std::filesystem::create_directories(dir / "not_a_plant" / "stuff");
  const Benchmark b = LoadBenchmark(dir.path());
  EXPECT_FALSE(b.has_manifest);
  ASSERT_EQ(b.plants.size(), 2u);
  EXPECT_EQ(b.plants[0].name, "a_plant");
  EXPECT_TRUE(b.plants[0].has_residuals);
}

}  // namespace
}  // namespace plantnerf::eval

namespace plantnerf::eval {
namespace {

TEST(ParseAlphaList, NumbersOrANamedError) {
  EXPECT_EQ(ParseAlphaList("0.05,0.1,0.2"), (std::vector<double>{0.05, 0.1, 0.2}));
  EXPECT_EQ(ParseAlphaList("0.1"), std::vector<double>{0.1});
  for (const char* bad : {"0.1,", "x", "0.1,0.2x", ""}) {
    try {
      ParseAlphaList(bad, "--alpha");
      FAIL() << "no error for \"" << bad << "\"";
    } catch (const UserError& e) {
      EXPECT_NE(std::string(e.what()).find("--alpha"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace plantnerf::eval
