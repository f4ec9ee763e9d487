// `plantnerf calibrate --plants <p1> <p2> … -o cal/ [--epsilon 1e-6] [--uncertainty total]
//  [--preset fast] [--frames 30]`: split-conformal calibration on held-out calibration plants
// (core/conformal). Reads each plant's `<plant>/maps/residuals.bin` (or a residuals.bin path
// given directly), writes the calibration store cal/scores.bin + cal/calibration.json.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "app/plantnerf/command.h"
#include "core/conformal/calibration_store.h"
#include "core/conformal/residual_file.h"
#include "core/util/check.h"
#include "core/util/logging.h"

namespace plantnerf {
namespace {

// Reads a plant folder (its maps/residuals.bin) or a residual file given directly.
conformal::PlantResiduals ReadPlantArgument(const std::string& arg) {
  const std::filesystem::path path(arg);
  if (std::filesystem::is_regular_file(path)) {
    // <plant>/maps/residuals.bin → plant name from the folder two levels up, else the stem.
    const std::filesystem::path plant_dir = path.parent_path().parent_path();
    const std::string name =
        plant_dir.filename().empty() ? path.stem().string() : plant_dir.filename().string();
    return conformal::ReadResidualFile(path, name);
  }
  return conformal::ReadPlantResiduals(path);
}

cli::CommandRunner SetupCalibrate(CLI::App* app, const cli::GlobalFlags& flags) {
  struct Args {
    std::vector<std::string> plants;
    std::string output;
    double epsilon = conformal::kDefaultEpsilon;
    std::string uncertainty = "total";
    std::string preset;
    int frames = 0;
  };
  auto args = std::make_shared<Args>();
  app->add_option("--plants", args->plants,
                  "Calibration plant projects (each with maps/residuals.bin), never test plants")
      ->required();
  app->add_option("-o,--output", args->output, "Output folder of the calibration store")
      ->required();
  app->add_option("--epsilon", args->epsilon, "Stabiliser of the score s = |c - ĉ| / sqrt(U + ε)")
      ->capture_default_str();
  app->add_option("--uncertainty", args->uncertainty,
                  "Which U normalises the scores: total, aleatoric or epistemic")
      ->capture_default_str();
  app->add_option("--preset", args->preset, "Field preset the plants were trained with (recorded)");
  app->add_option("--frames", args->frames, "Frames per plant N (recorded)");

  return [args, &flags]() {
    conformal::CalibrationOptions options;
    options.epsilon = args->epsilon;
    options.source = conformal::ParseUncertaintySource(args->uncertainty, "--uncertainty");
    options.preset = args->preset;
    options.frames_per_plant = args->frames;
    std::string error;
    if (!options.IsValid(&error)) throw UserError("calibrate", error);
    std::vector<conformal::PlantScores> plants;
    for (const std::string& p : args->plants) {
      const conformal::PlantResiduals residuals = ReadPlantArgument(p);
      LogInfo("calibration plant {}: {} rays", residuals.plant, residuals.size());
      plants.push_back(residuals.Scores(options.source, options.epsilon, p));
    }
    const conformal::CalibrationStore store = conformal::BuildCalibrationStore(plants, options);
    conformal::SaveCalibrationStore(store, args->output);
    const conformal::CalibrationSummary summary = conformal::SummarizeCalibration(store);
    std::string text = summary.message + "\n";
    for (size_t i = 0; i < summary.alphas.size(); ++i) {
      text += fmt::format("  alpha {:.2f}: q̂ = {:.4g}   plant-level λ̂ = {:.4g}\n",
                          summary.alphas[i], summary.q_hat[i], summary.plant_threshold[i]);
    }
    text += fmt::format("store written to {}", args->output);
    cli::PrintSummary(flags, summary.ToJson(), text);
    return static_cast<int>(kExitOk);
  };
}

}  // namespace
}  // namespace plantnerf

PLANTNERF_REGISTER_COMMAND(calibrate, "calibrate",
                           "Split-conformal calibration on held-out calibration plants",
                           plantnerf::SetupCalibrate);
