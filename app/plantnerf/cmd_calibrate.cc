// `plantnerf calibrate --plants <p1> <p2> … -o cal/ [--epsilon 1e-6] [--uncertainty total]
//  [--preset fast] [--frames 30] [--calibrate-on plant|all|background]`: split-conformal
// calibration on held-out calibration plants (core/conformal). Reads each plant's
// `<plant>/maps/residuals.bin` (or a residuals.bin path given directly), writes the calibration
// store cal/scores.bin + cal/calibration.json (+ scores_<stratum>.bin for the other stratum when
// the plants have masks). The work is pipeline::CalibrateFromPlants, as in `plantnerf batch`.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "app/plantnerf/command.h"
#include "core/conformal/calibration_store.h"
#include "core/pipeline/calibration_stage.h"
#include "core/util/check.h"

namespace plantnerf {
namespace {

cli::CommandRunner SetupCalibrate(CLI::App* app, const cli::GlobalFlags& flags) {
  struct Args {
    std::vector<std::string> plants;
    std::string output;
    double epsilon = conformal::kDefaultEpsilon;
    std::string uncertainty = "total";
    std::string preset;
    int frames = 0;
    std::string calibrate_on = "plant";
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
  app->add_option("--frames", args->frames, "Frames per plant N (recorded)")
      ->check(cli::IntegerIn(0, 100000));
  app->add_option("--calibrate-on", args->calibrate_on,
                  "Rays that give q̂ when the plants have masks: plant (the background rays kept "
                  "as their own stratum), all (pooled) or background; without masks: all")
      ->check(CLI::IsMember({"plant", "all", "background"}))
      ->capture_default_str();

  return [args, &flags]() {
    conformal::CalibrationOptions options;
    options.epsilon = args->epsilon;
    options.source = conformal::ParseUncertaintySource(args->uncertainty, "--uncertainty");
    options.preset = args->preset;
    options.frames_per_plant = args->frames;
    options.calibrate_on = conformal::ParseStratum(args->calibrate_on, "--calibrate-on");
    const std::vector<std::filesystem::path> plants(args->plants.begin(), args->plants.end());
    const conformal::CalibrationSummary summary =
        pipeline::CalibrateFromPlants(plants, options, args->output);
    const std::string text = pipeline::CalibrationReport(summary, args->output);
    cli::PrintSummary(flags, summary.ToJson(), text);
    return static_cast<int>(kExitOk);
  };
}

}  // namespace
}  // namespace plantnerf

PLANTNERF_REGISTER_COMMAND(calibrate, "calibrate",
                           "Split-conformal calibration on held-out calibration plants",
                           plantnerf::SetupCalibrate);
