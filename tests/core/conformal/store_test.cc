// The calibration store on disk: round trip, validation of every file, default options.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "core/conformal/calibration_store.h"
#include "core/util/check.h"
#include "core/util/file.h"
#include "tests/testing.h"

namespace plantnerf::conformal {
namespace {

std::vector<PlantScores> SomePlants() {
  return {{"plant_a", {0.3f, 0.1f, 0.2f}}, {"plant_b", {0.25f, 0.05f}}, {"plant_c", {0.4f}}};
}

TEST(CalibrationOptions, DefaultsAreValid) {
  std::string error;
  EXPECT_TRUE(CalibrationOptions().IsValid(&error)) << error;
  CalibrationOptions bad;
  bad.epsilon = 0.0;
  EXPECT_FALSE(bad.IsValid(&error));
  EXPECT_NE(error.find("epsilon"), std::string::npos);
}

TEST(CalibrationStore, BuildSaveLoadRoundTrip) {
  testing::TempDir dir;
  CalibrationOptions options;
  options.preset = "fast";
  options.frames_per_plant = 30;
  const CalibrationStore store = BuildCalibrationStore(SomePlants(), options);
  EXPECT_EQ(store.sorted_scores, (std::vector<float>{0.05f, 0.1f, 0.2f, 0.25f, 0.3f, 0.4f}));
  EXPECT_EQ(store.plant_of_score, (std::vector<uint16_t>{1, 0, 0, 1, 0, 2}));
  EXPECT_EQ(store.metadata.n, 6);
  SaveCalibrationStore(store, dir / "cal");
  EXPECT_EQ(testing::ListFiles(dir / "cal"),
            (std::vector<std::string>{"calibration.json", "scores.bin"}));
  const CalibrationStore loaded = LoadCalibrationStore(dir / "cal");
  EXPECT_EQ(loaded.sorted_scores, store.sorted_scores);
  EXPECT_EQ(loaded.plant_of_score, store.plant_of_score);
  EXPECT_EQ(loaded.metadata.plants, (std::vector<std::string>{"plant_a", "plant_b", "plant_c"}));
  EXPECT_EQ(loaded.metadata.rays_per_plant, (std::vector<int64_t>{3, 2, 1}));
  EXPECT_EQ(loaded.metadata.preset, "fast");
  EXPECT_EQ(loaded.metadata.frames_per_plant, 30);
  EXPECT_DOUBLE_EQ(loaded.metadata.epsilon, 1e-6);
  EXPECT_EQ(loaded.metadata.created_at, store.metadata.created_at);
  EXPECT_FLOAT_EQ(loaded.metadata.stats.median, 0.2f);
  EXPECT_FLOAT_EQ(loaded.metadata.stats.max, 0.4f);
  // n = 6: α = 0.3 → k = ceil(4.9) = 5 → 0.3; α = 0.1 → k = 7 > 6 → ∞.
  EXPECT_FLOAT_EQ(loaded.Quantile().Quantile(0.3), 0.3f);
  EXPECT_TRUE(std::isinf(loaded.Quantile().Quantile(0.1)));
  const std::vector<PlantScores> per_plant = loaded.PerPlantScores();
  ASSERT_EQ(per_plant.size(), 3u);
  EXPECT_EQ(per_plant[0].scores, (std::vector<float>{0.1f, 0.2f, 0.3f}));
  EXPECT_EQ(per_plant[1].scores, (std::vector<float>{0.05f, 0.25f}));
  // CRC with 3 plants: α = 0.5 ⇒ R̂ ≤ (0.5·4 − 1)/3 = 1/3.
  const PlantRiskControl crc = loaded.RiskControl();
  EXPECT_LE(crc.EmpiricalRisk(crc.Threshold(0.5)), 1.0 / 3.0 + 1e-12);
  const CalibrationSummary summary = SummarizeCalibration(loaded);
  EXPECT_EQ(summary.num_scores, 6);
  EXPECT_EQ(summary.ToJson()["q_hat"][0], "inf");
}

TEST(CalibrationStore, RejectsBadScoresNamingThePlant) {
  std::vector<PlantScores> plants = SomePlants();
  plants[1].scores[1] = std::nanf("");
  try {
    BuildCalibrationStore(plants, CalibrationOptions());
    FAIL();
  } catch (const UserError& e) {
    EXPECT_EQ(e.where(), "plant_b");
  }
  plants[1].scores[1] = -0.1f;
  EXPECT_THROW(BuildCalibrationStore(plants, CalibrationOptions()), UserError);
  plants[1].scores.clear();
  EXPECT_THROW(BuildCalibrationStore(plants, CalibrationOptions()), UserError);
}

// Corrupts scores.bin in place and expects a UserError naming it.
void ExpectCorruptScoresRejected(const std::filesystem::path& dir,
                                 const std::function<void(std::string*)>& corrupt) {
  std::string bytes = ReadFileToString(dir / "scores.bin");
  const std::string original = bytes;
  corrupt(&bytes);
  WriteFileAtomic(dir / "scores.bin", bytes);
  try {
    LoadCalibrationStore(dir);
    ADD_FAILURE() << "corrupt scores.bin accepted";
  } catch (const UserError& e) {
    EXPECT_NE(e.where().find("scores.bin"), std::string::npos) << e.what();
  }
  WriteFileAtomic(dir / "scores.bin", original);
}

TEST(CalibrationStore, LoadRejectsCorruptFiles) {
  testing::TempDir dir;
  SaveCalibrationStore(BuildCalibrationStore(SomePlants(), CalibrationOptions()), dir.path());
  ASSERT_NO_THROW(LoadCalibrationStore(dir.path()));
  const float nan = std::nanf(""), negative = -1.0f, small = 0.01f;
  ExpectCorruptScoresRejected(dir.path(),
                              [&](std::string* b) { std::memcpy(b->data() + 32 + 4, &nan, 4); });
  ExpectCorruptScoresRejected(dir.path(),
                              [&](std::string* b) { std::memcpy(b->data() + 32, &negative, 4); });
  ExpectCorruptScoresRejected(dir.path(),
                              [&](std::string* b) { std::memcpy(b->data() + 32 + 8, &small, 4); });
  ExpectCorruptScoresRejected(dir.path(), [](std::string* b) { b->resize(b->size() - 2); });
  ExpectCorruptScoresRejected(dir.path(), [](std::string* b) { (*b)[0] = 'X'; });
  ExpectCorruptScoresRejected(dir.path(), [](std::string* b) { (*b)[b->size() - 2] = 9; });
  // Metadata that does not match the scores.
  Json j = ReadJsonFile(dir / "calibration.json");
  j["n"] = 7;
  WriteJsonFile(dir / "calibration.json", j);
  EXPECT_THROW(LoadCalibrationStore(dir.path()), UserError);
  j["n"] = 6;
  j["epsilon"] = -1.0;
  WriteJsonFile(dir / "calibration.json", j);
  EXPECT_THROW(LoadCalibrationStore(dir.path()), UserError);
  EXPECT_THROW(LoadCalibrationStore(dir / "missing"), UserError);
}

}  // namespace
}  // namespace plantnerf::conformal
