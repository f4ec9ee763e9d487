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
void WritePlant(const std::filesystem::path& dir, Rng* rng, int rays = 4000) {
  std::vector<float> pred, truth, u_al, u_ep;
  for (int j = 0; j < rays; ++j) {
    const double ua = std::exp(rng->Uniform(-7.0, -3.0)), ue = std::exp(rng->Uniform(-8.0, -4.0));
    const double sigma = 1.5 * std::sqrt(ua + ue);
    for (int c = 0; c < 3; ++c) {
      pred.push_back(0.5f);
      truth.push_back(static_cast<float>(0.5 + sigma * rng->Normal()));
    }
    u_al.push_back(static_cast<float>(ua));
    u_ep.push_back(static_cast<float>(ue));
  }
  WriteResidualFile(ResidualFilePath(dir), pred, truth, u_al, u_ep);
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

}  // namespace
}  // namespace plantnerf::conformal
