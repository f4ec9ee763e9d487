// Plant / background strata: Mondrian split conformal's per-stratum finite-sample coverage,
// plant flags in residual files (version 3, older versions still read), stores with strata.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "core/conformal/calibration_store.h"
#include "core/conformal/residual_file.h"
#include "core/conformal/strata.h"
#include "core/util/check.h"
#include "core/util/file.h"
#include "core/util/rng.h"
#include "tests/testing.h"

namespace plantnerf::conformal {
namespace {

// A plant of `n_plant` plant rays with scores |z|·3 and `n_bg` background rays with scores
// |z|·0.3 (U = 1, so the score is the error up to ε).
StratifiedResiduals DrawPlant(const std::string& name, int n_plant, int n_bg, Rng* rng) {
  StratifiedResiduals r;
  r.residuals.plant = name;
  for (int j = 0; j < n_plant + n_bg; ++j) {
    const bool plant = j < n_plant;
    r.residuals.error.push_back(static_cast<float>(std::abs(rng->Normal()) * (plant ? 3.0 : 0.3)));
    r.residuals.u_al.push_back(1.0f);
    r.residuals.u_ep.push_back(0.0f);
    r.plant.push_back(plant ? 1 : 0);
  }
  return r;
}

// E[coverage] of stratum s is k_s/(n_s + 1) with k_s = ⌈(n_s + 1)(1 − α)⌉, inside
// [1 − α, 1 − α + 1/(n_s + 1)], for each stratum on its own, over many independent draws. The
// pooled q̂ misses the plant stratum's bound by far (what the strata fix).
TEST(Strata, MondrianCoverageIsExactPerStratum) {
  Rng rng(testing::kTestSeed);
  const std::vector<double> alphas = {0.05, 0.10, 0.15, 0.20};
  constexpr int kTrials = 3000;
  // Plant rays are the minority, as on the synth benchmark: 19 vs 400 calibration rays.
  constexpr int kCalPlant = 19, kCalBackground = 400, kTestRays = 30;
  std::vector<std::vector<double>> sum(2, std::vector<double>(alphas.size(), 0.0));
  std::vector<std::vector<double>> sum_sq = sum;
  std::vector<double> pooled_plant(alphas.size(), 0.0);
  for (int t = 0; t < kTrials; ++t) {
    const std::vector<StratifiedResiduals> cal = {DrawPlant("cal", kCalPlant, kCalBackground, &rng)};
    const std::vector<StratifiedResiduals> test = {DrawPlant("test", kTestRays, kTestRays, &rng)};
    const auto strata = EvaluatePlantBackgroundStrata(cal, test, alphas, 1e-6);
    ASSERT_EQ(strata.size(), 2u);
    ASSERT_EQ(strata[0].stratum, "plant");
    ASSERT_EQ(strata[1].stratum, "background");
    ASSERT_EQ(strata[0].calibration_rays, kCalPlant);
    ASSERT_EQ(strata[1].calibration_rays, kCalBackground);
    for (int s = 0; s < 2; ++s) {
      ASSERT_EQ(strata[s].test_rays, kTestRays);
      for (size_t a = 0; a < alphas.size(); ++a) {
        const double c = strata[s].coverage[a].pooled;
        sum[s][a] += c;
        sum_sq[s][a] += c * c;
      }
    }
    const auto pooled = EvaluatePooledOnStrata(cal, test, alphas, 1e-6);
    ASSERT_EQ(pooled[0].stratum, "plant_pooled_q");
    for (size_t a = 0; a < alphas.size(); ++a) pooled_plant[a] += pooled[0].coverage[a].pooled;
  }
  for (int s = 0; s < 2; ++s) {
    const int n = s == 0 ? kCalPlant : kCalBackground;
    for (size_t a = 0; a < alphas.size(); ++a) {
      const double mean = sum[s][a] / kTrials;
      const double var = sum_sq[s][a] / kTrials - mean * mean;
      const double se = std::sqrt(var / kTrials);
      const double exact = static_cast<double>(ConformalRank(n, alphas[a])) / (n + 1);
      const double lo = 1.0 - alphas[a], hi = 1.0 - alphas[a] + 1.0 / (n + 1);
      EXPECT_NEAR(mean, exact, 4 * se) << "stratum " << s << " alpha " << alphas[a];
      EXPECT_GE(mean, lo - 4 * se) << "stratum " << s << " alpha " << alphas[a];
      EXPECT_LE(mean, hi + 4 * se) << "stratum " << s << " alpha " << alphas[a];
    }
  }
  // The pooled q̂ is set by the 95 % background rays: the plant rays are far under-covered here.
  for (size_t a = 0; a < alphas.size(); ++a) {
    EXPECT_LT(pooled_plant[a] / kTrials, 1.0 - alphas[a] - 0.2) << alphas[a];
  }
}

TEST(Strata, SelectAndNames) {
  StratifiedResiduals r;
  r.residuals = {"p", {1.0f, 2.0f, 3.0f}, {0.1f, 0.2f, 0.3f}, {0.0f, 0.0f, 0.0f}};
  EXPECT_FALSE(r.HasStrata());
  EXPECT_EQ(SelectStratum(r, CalibrationStratum::kAll).size(), 3u);
  EXPECT_THROW(SelectStratum(r, CalibrationStratum::kPlant), InvariantError);
  r.plant = {1, 0, 1};
  const PlantResiduals plant = SelectStratum(r, CalibrationStratum::kPlant);
  EXPECT_EQ(plant.error, (std::vector<float>{1.0f, 3.0f}));
  EXPECT_EQ(plant.u_al, (std::vector<float>{0.1f, 0.3f}));
  EXPECT_EQ(SelectStratum(r, CalibrationStratum::kBackground).error, (std::vector<float>{2.0f}));
  for (auto s : {CalibrationStratum::kAll, CalibrationStratum::kPlant, CalibrationStratum::kBackground}) {
    EXPECT_EQ(ParseStratum(StratumName(s), "x"), s);
  }
  EXPECT_THROW(ParseStratum("leaves", "--calibrate-on"), UserError);
  // Plants without flags are refused by the strata evaluation, naming the plant.
  StratifiedResiduals bare;
  bare.residuals = r.residuals;
  EXPECT_THROW(EvaluatePlantBackgroundStrata({bare}, {r}, {0.1}, 1e-6), UserError);
}

TEST(ResidualFile, PlantFlagsVersion3RoundTripAndOlderFiles) {
  testing::TempDir dir;
  const std::vector<float> pred = {0.1f, 0.2f, 0.3f, 0.5f, 0.5f, 0.5f, 0.2f, 0.2f, 0.2f};
  const std::vector<float> truth = {0.1f, 0.2f, 0.7f, 0.8f, 0.9f, 0.5f, 0.3f, 0.2f, 0.1f};
  const std::vector<float> u_al = {0.01f, 0.02f, 0.03f}, u_ep = {0.0f, 0.03f, 0.001f};
  const std::vector<uint8_t> regions = {2, 0, 5}, plant = {1, 0, 1};
  const auto path = dir / "p" / "maps" / "residuals.bin";

  // Labels and flags.
  WriteResidualFile(path, pred, truth, u_al, u_ep, regions, plant);
  ResidualFileData d = ReadPlantResidualData(dir / "p");
  EXPECT_EQ(d.version, 3u);
  EXPECT_EQ(d.regions, regions);
  EXPECT_EQ(d.plant, plant);
  EXPECT_EQ(d.residuals.u_ep, u_ep);
  EXPECT_EQ(ReadFileToString(path).size(), 32u + 3 * 32 + 3 + 3);
  EXPECT_EQ(PlantFlagsOf(d), plant);

  // Flags without labels.
  WriteResidualFile(path, pred, truth, u_al, u_ep, {}, plant);
  d = ReadResidualFileData(path, "p");
  EXPECT_EQ(d.version, 3u);
  EXPECT_TRUE(d.regions.empty());
  EXPECT_EQ(d.plant, plant);
  // Truncated: one flag byte missing.
  std::string bytes = ReadFileToString(path);
  bytes.resize(bytes.size() - 1);
  WriteFileAtomic(path, bytes);
  EXPECT_THROW(ReadResidualFile(path, "p"), UserError);
  // A flag that is neither 0 nor 1, in a file or given to the writer.
  WriteResidualFile(path, pred, truth, u_al, u_ep, {}, plant);
  bytes = ReadFileToString(path);
  bytes.back() = 7;
  WriteFileAtomic(path, bytes);
  EXPECT_THROW(ReadResidualFile(path, "p"), UserError);
  EXPECT_THROW(WriteResidualFile(path, pred, truth, u_al, u_ep, {}, std::vector<uint8_t>{0, 2, 1}),
               UserError);
  EXPECT_THROW(WriteResidualFile(path, pred, truth, u_al, u_ep, {}, std::vector<uint8_t>{0, 1}),
               UserError);
  // Unknown column bits are refused.
  WriteResidualFile(path, pred, truth, u_al, u_ep, {}, plant);
  bytes = ReadFileToString(path);
  bytes[24] = static_cast<char>(bytes[24] | 8);
  WriteFileAtomic(path, bytes);
  EXPECT_THROW(ReadResidualFile(path, "p"), UserError);

  // Version 2 (labels, no flags) is still what a writer without flags writes, and reads with
  // flags derived from the labels; version 1 has none.
  WriteResidualFile(path, pred, truth, u_al, u_ep, regions);
  d = ReadResidualFileData(path, "p");
  EXPECT_EQ(d.version, 2u);
  EXPECT_TRUE(d.plant.empty());
  EXPECT_EQ(PlantFlagsOf(d), (std::vector<uint8_t>{1, 0, 1}));
  EXPECT_TRUE(ToStratified(d).HasStrata());
  WriteResidualFile(path, pred, truth, u_al, u_ep);
  d = ReadResidualFileData(path, "p");
  EXPECT_EQ(d.version, 1u);
  EXPECT_TRUE(PlantFlagsOf(d).empty());
  EXPECT_FALSE(ToStratified(d).HasStrata());
}

TEST(CalibrationStore, StrataRoundTripAndVersion1StillLoads) {
  testing::TempDir dir;
  CalibrationOptions options;
  const std::vector<PlantScores> plant = {{"a", {0.3f, 0.1f}}, {"b", {0.2f}}};
  const std::vector<PlantScores> background = {{"a", {0.01f, 0.03f, 0.02f}}, {"b", {}}};
  CalibrationStore store = BuildCalibrationStore(plant, options, "plant");
  AddStratum(&store, "background", background);
  EXPECT_THROW(AddStratum(&store, "background", background), UserError);  // twice
  EXPECT_THROW(AddStratum(&store, "all", {{"a", {0.1f}}}), UserError);     // other plants
  EXPECT_THROW(AddStratum(&store, "all", {{"b", {0.1f}}, {"a", {0.1f}}}), UserError);  // order
  SaveCalibrationStore(store, dir / "cal");
  EXPECT_EQ(testing::ListFiles(dir / "cal"),
            (std::vector<std::string>{"calibration.json", "scores.bin", "scores_background.bin"}));
  const Json meta = ReadJsonFile(dir / "cal" / "calibration.json");
  EXPECT_EQ(meta["version"], 2);
  EXPECT_EQ(meta["stratum"], "plant");
  EXPECT_EQ(meta["variance_convention"], "per_channel");
  ASSERT_EQ(meta["strata"].size(), 2u);
  EXPECT_EQ(meta["strata"][1]["name"], "background");
  EXPECT_EQ(meta["strata"][1]["n"], 3);

  const CalibrationStore loaded = LoadCalibrationStore(dir / "cal");
  EXPECT_EQ(loaded.metadata.stratum, "plant");
  EXPECT_EQ(loaded.metadata.variance_convention, kVarianceConventionPerChannel);
  EXPECT_EQ(loaded.StratumNames(), (std::vector<std::string>{"plant", "background"}));
  EXPECT_EQ(loaded.sorted_scores, (std::vector<float>{0.1f, 0.2f, 0.3f}));
  ASSERT_EQ(loaded.other_strata.size(), 1u);
  EXPECT_EQ(loaded.other_strata[0].sorted_scores, (std::vector<float>{0.01f, 0.02f, 0.03f}));
  EXPECT_EQ(loaded.other_strata[0].rays_per_plant, (std::vector<int64_t>{3, 0}));
  // n = 3: α = 0.25 → k = 3 → the largest score of each stratum.
  EXPECT_FLOAT_EQ(loaded.StratumQuantile("plant").Quantile(0.25), 0.3f);
  EXPECT_FLOAT_EQ(loaded.StratumQuantile("background").Quantile(0.25), 0.03f);
  EXPECT_THROW(loaded.StratumQuantile("all"), UserError);
  const CalibrationSummary summary = SummarizeCalibration(loaded);
  EXPECT_EQ(summary.stratum, "plant");
  EXPECT_EQ(summary.strata, (std::vector<std::string>{"plant", "background"}));
  EXPECT_EQ(summary.strata_n, (std::vector<int64_t>{3, 3}));

  // A further stratum's file that disagrees with calibration.json is refused.
  std::string bg = ReadFileToString(dir / "cal" / "scores_background.bin");
  bg.resize(bg.size() - 2);
  WriteFileAtomic(dir / "cal" / "scores_background.bin", bg);
  EXPECT_THROW(LoadCalibrationStore(dir / "cal"), UserError);

  // A version 1 store (as written before strata): pooled, variance convention unknown.
  const CalibrationStore pooled = BuildCalibrationStore(plant, options);
  SaveCalibrationStore(pooled, dir / "v1");
  Json v1 = ReadJsonFile(dir / "v1" / "calibration.json");
  for (const char* key : {"stratum", "variance_convention", "note", "strata"}) v1.erase(key);
  v1["version"] = 1;
  WriteJsonFile(dir / "v1" / "calibration.json", v1);
  const CalibrationStore old = LoadCalibrationStore(dir / "v1");
  EXPECT_EQ(old.metadata.version, 1);
  EXPECT_EQ(old.metadata.stratum, "all");
  EXPECT_EQ(old.metadata.variance_convention, "");
  EXPECT_TRUE(old.other_strata.empty());
  EXPECT_EQ(old.sorted_scores, loaded.sorted_scores);
  // A version 2 store must name its stratum.
  Json v2 = ReadJsonFile(dir / "v1" / "calibration.json");
  v2["version"] = 2;
  WriteJsonFile(dir / "v1" / "calibration.json", v2);
  EXPECT_THROW(LoadCalibrationStore(dir / "v1"), UserError);
}

}  // namespace
}  // namespace plantnerf::conformal
