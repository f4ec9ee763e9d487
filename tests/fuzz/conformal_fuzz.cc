// The calibration store (calibration.json + scores.bin) and the residual file of a calibration
// plant, as `calibrate` and `coverage` read them.
#include "core/conformal/calibration_store.h"
#include "core/conformal/residual_file.h"
#include "tests/fuzz/fuzz_targets.h"

namespace plantnerf::fuzz {

int FuzzCalibrationStore(const uint8_t* data, size_t size) {
  QuietLogs();
  const std::filesystem::path& dir = ScratchDir("calibration");
  WriteSections(dir, SplitSections({reinterpret_cast<const char*>(data), size}, "calibration.json"));
  RunReader([&] {
    const conformal::CalibrationStore store = conformal::LoadCalibrationStore(dir);
    // What `calibrate` prints and `coverage` uses: q̂(α), the plant-level thresholds.
    (void)conformal::SummarizeCalibration(store).ToJson();
  });
  return 0;
}

int FuzzResiduals(const uint8_t* data, size_t size) {
  QuietLogs();
  const std::filesystem::path plant = ScratchDir("residuals") / "plant";
  WriteBytes(conformal::ResidualFilePath(plant), {reinterpret_cast<const char*>(data), size});
  RunReader([&] { (void)conformal::ReadPlantResidualData(plant); });
  return 0;
}

}  // namespace plantnerf::fuzz
