// `plantnerf calibrate` and `plantnerf coverage` end to end on synthetic residual files.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "core/conformal/residual_file.h"
#include "core/util/json.h"
#include "core/util/rng.h"
#include "tests/testing.h"

namespace plantnerf::conformal {
namespace {

// A plant whose true colours scatter 1.5× more than its uncertainty says (overconfident).
// With `masked`, every 10th ray is a plant ray whose colours scatter 4× more (a stratum of its own).
void WritePlant(const std::filesystem::path& dir, Rng* rng, int rays = 4000, bool masked = false) {
  std::vector<float> pred, truth, u_al, u_ep;
  std::vector<uint8_t> plant;
  for (int j = 0; j < rays; ++j) {
    const double ua = std::exp(rng->Uniform(-7.0, -3.0)), ue = std::exp(rng->Uniform(-8.0, -4.0));
    const bool is_plant = masked && j % 10 == 0;
    if (masked) plant.push_back(is_plant ? 1 : 0);
    const double sigma = (is_plant ? 6.0 : 1.5) * std::sqrt(ua + ue);
    for (int c = 0; c < 3; ++c) {
      pred.push_back(0.5f);
      truth.push_back(static_cast<float>(0.5 + sigma * rng->Normal()));
    }
    u_al.push_back(static_cast<float>(ua));
    u_ep.push_back(static_cast<float>(ue));
  }
  WriteResidualFile(ResidualFilePath(dir), pred, truth, u_al, u_ep, {}, plant);
}

TEST(ConformalCli, CalibrateThenCoverage) {
  testing::TempDir dir;
  Rng rng(testing::kTestSeed);
  for (const char* p : {"cal1", "cal2", "cal3", "test1", "test2"}) WritePlant(dir / p, &rng);
  const std::string d = dir.path().string();
  const auto cal = testing::RunPlantnerf(fmt::format(
      "calibrate --plants {0}/cal1 {0}/cal2 {0}/cal3 -o {0}/cal --preset fast --frames 30", d));
  ASSERT_EQ(cal.exit_code, 0) << cal.output;
  EXPECT_NE(cal.output.find("calibrated on 3 plants"), std::string::npos) << cal.output;
  EXPECT_EQ(testing::ListFiles(dir / "cal"),
            (std::vector<std::string>{"calibration.json", "scores.bin"}));
  const Json meta = ReadJsonFile(dir / "cal" / "calibration.json");
  EXPECT_EQ(meta["n"], 12000);
  EXPECT_EQ(meta["preset"], "fast");
  // No masks: pooled over all rays as before, and said so.
  EXPECT_EQ(meta["stratum"], "all");
  EXPECT_NE(meta["note"].get<std::string>().find("no plant mask"), std::string::npos) << meta.dump();
  EXPECT_NE(cal.output.find("no plant mask"), std::string::npos) << cal.output;

  const auto cov = testing::RunPlantnerf(fmt::format(
      "--json coverage --cal {0}/cal --plants {0}/test1 {0}/test2 --alpha 0.1,0.2 -o {0}/cov.json",
      d));
  ASSERT_EQ(cov.exit_code, 0) << cov.output;
  const Json j = ReadJsonFile(dir / "cov.json");
  ASSERT_EQ(j["methods"][0]["method"], "conformal");
  ASSERT_EQ(j["methods"][2]["method"], "mc_dropout");
  const double conformal = j["methods"][0]["at_alpha"][0]["coverage_pooled"];
  const double mc = j["methods"][2]["at_alpha"][0]["coverage_pooled"];
  EXPECT_NEAR(conformal, 0.9, 0.02);
  EXPECT_LT(mc, 0.8);  // overconfident uncertainty under-covers without calibration
  EXPECT_EQ(j["methods"][0]["at_alpha"][0]["coverage_per_plant"].size(), 2u);

  // Bad input: clear errors, exit code 1.
  const auto bad_alpha = testing::RunPlantnerf(
      fmt::format("coverage --cal {0}/cal --plants {0}/test1 --alpha 1.5", d));
  EXPECT_EQ(bad_alpha.exit_code, 1) << bad_alpha.output;
  EXPECT_NE(bad_alpha.output.find("alpha"), std::string::npos) << bad_alpha.output;
  const auto missing =
      testing::RunPlantnerf(fmt::format("calibrate --plants {0}/nope -o {0}/c2", d));
  EXPECT_EQ(missing.exit_code, 1) << missing.output;
  EXPECT_NE(missing.output.find("residuals.bin"), std::string::npos) << missing.output;
}

TEST(ConformalCli, PlantMasksGiveTwoStrata) {
  testing::TempDir dir;
  Rng rng(testing::kTestSeed + 1);
  for (const char* p : {"cal1", "cal2", "cal3", "test1", "test2"}) {
    WritePlant(dir / p, &rng, 6000, /*masked=*/true);
  }
  const std::string d = dir.path().string();
  const auto cal = testing::RunPlantnerf(
      fmt::format("calibrate --plants {0}/cal1 {0}/cal2 {0}/cal3 -o {0}/cal", d));
  ASSERT_EQ(cal.exit_code, 0) << cal.output;
  EXPECT_EQ(testing::ListFiles(dir / "cal"),
            (std::vector<std::string>{"calibration.json", "scores.bin", "scores_background.bin"}));
  const Json meta = ReadJsonFile(dir / "cal" / "calibration.json");
  EXPECT_EQ(meta["stratum"], "plant");
  EXPECT_EQ(meta["n"], 1800);
  EXPECT_EQ(meta["variance_convention"], "per_channel");
  EXPECT_EQ(meta["strata"][1]["name"], "background");
  EXPECT_EQ(meta["strata"][1]["n"], 16200);

  // Each stratum on target under its own q̂; under the pooled q̂ the plant rays under-cover.
  const auto cov = testing::RunPlantnerf(fmt::format(
      "coverage --cal {0}/cal --plants {0}/test1 {0}/test2 --alpha 0.1 -o {0}/cov.json", d));
  ASSERT_EQ(cov.exit_code, 0) << cov.output;
  Json j = ReadJsonFile(dir / "cov.json");
  EXPECT_EQ(j["stratum"], "plant");
  ASSERT_EQ(j["strata"].size(), 2u);
  EXPECT_EQ(j["strata"][0]["stratum"], "plant");
  EXPECT_EQ(j["strata"][0]["test_rays"], 1200);
  EXPECT_NEAR(j["strata"][0]["at_alpha"][0]["coverage"].get<double>(), 0.9, 0.03);
  EXPECT_EQ(j["strata"][1]["stratum"], "background");
  EXPECT_NEAR(j["strata"][1]["at_alpha"][0]["coverage"].get<double>(), 0.9, 0.015);
  EXPECT_EQ(j["strata"][0]["at_alpha"][0]["per_plant"].size(), 2u);
  EXPECT_NEAR(j["methods"][0]["at_alpha"][0]["coverage_pooled"].get<double>(), 0.9, 0.03);

  const auto pooled = testing::RunPlantnerf(fmt::format(
      "coverage --cal-plants {0}/cal1 {0}/cal2 {0}/cal3 --plants {0}/test1 {0}/test2 --alpha 0.1 "
      "-o {0}/cov2.json",
      d));
  ASSERT_EQ(pooled.exit_code, 0) << pooled.output;
  j = ReadJsonFile(dir / "cov2.json");
  ASSERT_EQ(j["strata"].size(), 4u);
  EXPECT_EQ(j["strata"][2]["stratum"], "plant_pooled_q");
  EXPECT_LT(j["strata"][2]["at_alpha"][0]["coverage"].get<double>(), 0.6);
  EXPECT_NEAR(j["strata"][0]["at_alpha"][0]["coverage"].get<double>(), 0.9, 0.03);

  // --calibrate-on all: one pooled stratum, as before masks.
  const auto all = testing::RunPlantnerf(fmt::format(
      "calibrate --plants {0}/cal1 {0}/cal2 -o {0}/cal_all --calibrate-on all", d));
  ASSERT_EQ(all.exit_code, 0) << all.output;
  EXPECT_EQ(ReadJsonFile(dir / "cal_all" / "calibration.json")["stratum"], "all");
  EXPECT_EQ(testing::ListFiles(dir / "cal_all"),
            (std::vector<std::string>{"calibration.json", "scores.bin"}));
  const auto bad = testing::RunPlantnerf(fmt::format(
      "calibrate --plants {0}/cal1 -o {0}/cal_bad --calibrate-on leaves", d));
  EXPECT_NE(bad.exit_code, 0);
}

}  // namespace
}  // namespace plantnerf::conformal
