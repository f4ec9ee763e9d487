// The per-plant residual file (<plant>/maps/residuals.bin) and the EvaluateWithStore path.
#include "core/conformal/residual_file.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "core/conformal/calibration_store.h"
#include "core/conformal/evaluate.h"
#include "core/util/check.h"
#include "core/util/file.h"
#include "core/util/rng.h"
#include "tests/testing.h"

namespace plantnerf::conformal {
namespace {

TEST(ResidualFile, RoundTripAndValidation) {
  testing::TempDir dir;
  const std::vector<float> pred = {0.1f, 0.2f, 0.3f, 0.5f, 0.5f, 0.5f};
  const std::vector<float> truth = {0.1f, 0.2f, 0.7f, 0.8f, 0.9f, 0.5f};
  const std::vector<float> u_al = {0.01f, 0.02f}, u_ep = {0.0f, 0.03f};
  const auto path = ResidualFilePath(dir / "plantA");
  WriteResidualFile(path, pred, truth, u_al, u_ep);
  const PlantResiduals r = ReadPlantResiduals(dir / "plantA");
  EXPECT_EQ(r.plant, "plantA");
  ASSERT_EQ(r.size(), 2u);
  EXPECT_NEAR(r.error[0], 0.4f, 1e-6);
  EXPECT_NEAR(r.error[1], 0.5f, 1e-6);
  EXPECT_EQ(r.u_al, u_al);
  EXPECT_EQ(r.u_ep, u_ep);
  EXPECT_THROW(WriteResidualFile(path, pred, truth, u_al, std::vector<float>{0.0f}), UserError);
  EXPECT_THROW(WriteResidualFile(path, pred, truth, u_al, std::vector<float>{0.0f, -1.0f}),
               UserError);
  // Corruption: truncated, bad magic, NaN inside: all name the file.
  const std::string good = ReadFileToString(path);
  for (int kind = 0; kind < 3; ++kind) {
    std::string bad = good;
    if (kind == 0) bad.resize(bad.size() - 4);
    if (kind == 1) bad[0] = 'Q';
    if (kind == 2) {
      const float nan = std::nanf("");
      std::memcpy(bad.data() + 24 + 4 * 6, &nan, 4);
    }
    WriteFileAtomic(path, bad);
    try {
      ReadResidualFile(path, "plantA");
      ADD_FAILURE() << "corrupt file accepted, kind " << kind;
    } catch (const UserError& e) {
      EXPECT_NE(std::string(e.what()).find("residuals.bin"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(ReadPlantResiduals(dir / "missing"), UserError);
}

TEST(ResidualFile, RegionLabelsVersion2AndVersion1StillLoads) {
  testing::TempDir dir;
  const std::vector<float> pred = {0.1f, 0.2f, 0.3f, 0.5f, 0.5f, 0.5f};
  const std::vector<float> truth = {0.1f, 0.2f, 0.7f, 0.8f, 0.9f, 0.5f};
  const std::vector<float> u_al = {0.01f, 0.02f}, u_ep = {0.0f, 0.03f};
  const std::vector<uint8_t> regions = {2, 5};
  const auto path = dir / "p" / "maps" / "residuals.bin";
  WriteResidualFile(path, pred, truth, u_al, u_ep, regions);
  ResidualFileData d = ReadPlantResidualData(dir / "p");
  EXPECT_EQ(d.version, 2u);
  EXPECT_EQ(d.regions, regions);
  EXPECT_EQ(d.residuals.plant, "p");
  EXPECT_EQ(d.residuals.u_ep, u_ep);
  EXPECT_EQ(ReadResidualFile(path, "p").size(), 2u);  // the old reader API ignores the labels
  // One label short: refused, naming the file.
  EXPECT_THROW(WriteResidualFile(path, pred, truth, u_al, u_ep, std::vector<uint8_t>{1}), UserError);
  // A v2 file with its label bytes cut off is corrupt.
  std::string v2 = ReadFileToString(path);
  v2.resize(v2.size() - 1);
  WriteFileAtomic(path, v2);
  EXPECT_THROW(ReadResidualFile(path, "p"), UserError);
  // A version 1 file, byte for byte as written before version 2, still loads (no labels).
  std::string v1(8, ' ');
  std::memcpy(v1.data(), "PNRESID1", 8);
  const uint32_t version = 1, floats = 8;
  const uint64_t n = 2;
  v1.append(reinterpret_cast<const char*>(&version), 4);
  v1.append(reinterpret_cast<const char*>(&floats), 4);
  v1.append(reinterpret_cast<const char*>(&n), 8);
  for (int j = 0; j < 2; ++j) {
    const float ray[8] = {pred[3 * j], pred[3 * j + 1], pred[3 * j + 2], truth[3 * j],
                          truth[3 * j + 1], truth[3 * j + 2], u_al[j], u_ep[j]};
    v1.append(reinterpret_cast<const char*>(ray), sizeof(ray));
  }
  WriteFileAtomic(path, v1);
  d = ReadResidualFileData(path, "p");
  EXPECT_EQ(d.version, 1u);
  EXPECT_TRUE(d.regions.empty());
  EXPECT_NEAR(d.residuals.error[1], 0.5f, 1e-6);
  // Without labels the writer still writes version 1, identical to the old bytes.
  WriteResidualFile(path, pred, truth, u_al, u_ep);
  EXPECT_EQ(ReadFileToString(path), v1);
  // An unknown version is refused.
  std::string v9 = v1;
  v9[8] = 9;
  WriteFileAtomic(path, v9);
  EXPECT_THROW(ReadResidualFile(path, "p"), UserError);
}

TEST(EvaluateWithStore, MatchesEvaluateMethodsForSharedMethods) {
  Rng rng(testing::kTestSeed);
  auto plant = [&](const std::string& name) {
    PlantResiduals p;
    p.plant = name;
    for (int j = 0; j < 3000; ++j) {
      const double u = std::exp(rng.Uniform(-6.0, -2.0));
      p.u_al.push_back(static_cast<float>(0.7 * u));
      p.u_ep.push_back(static_cast<float>(0.3 * u));
      p.error.push_back(static_cast<float>(1.3 * std::sqrt(u) * std::abs(rng.Normal())));
    }
    return p;
  };
  const std::vector<PlantResiduals> cal = {plant("c1"), plant("c2"), plant("c3")};
  const std::vector<PlantResiduals> test = {plant("t1"), plant("t2")};
  const CoverageOptions options;
  const auto full = EvaluateMethods(cal, test, options);
  const CalibrationStore store = BuildCalibrationStore(
      ScoresOfPlants(cal, UncertaintySource::kTotal, options.epsilon), CalibrationOptions());
  const auto from_store = EvaluateWithStore(store, test, options);
  ASSERT_EQ(from_store.size(), 5u);
  EXPECT_EQ(from_store[0].method.name, "conformal");
  EXPECT_EQ(from_store[2].method.name, "mc_dropout");
  for (size_t i = 0; i < options.alphas.size(); ++i) {
    EXPECT_EQ(from_store[0].at_alpha[i].scale, full[0].at_alpha[i].scale);
    EXPECT_EQ(from_store[0].at_alpha[i].coverage.pooled, full[0].at_alpha[i].coverage.pooled);
    EXPECT_EQ(from_store[2].at_alpha[i].coverage.pooled, full[2].at_alpha[i].coverage.pooled);
  }
  EXPECT_EQ(from_store[0].reliability.ece, full[0].reliability.ece);
}

}  // namespace
}  // namespace plantnerf::conformal
