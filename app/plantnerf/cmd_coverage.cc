// `plantnerf coverage --cal cal/ --plants <p3> … [--alpha 0.05,0.1,0.15,0.2] [-o coverage.json]`
// or `--cal-plants <p1> <p2> …` instead of --cal: coverage (pooled and per plant), mean interval
// width, ECE, AUSE and NLL of conformal vs uncalibrated MC-Dropout (and the aleatoric-only /
// epistemic-only baselines) on the test plants' maps/residuals.bin (core/conformal).
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "app/plantnerf/command.h"
#include "core/conformal/calibration_store.h"
#include "core/conformal/evaluate.h"
#include "core/conformal/residual_file.h"
#include "core/util/check.h"
#include "core/util/json.h"

namespace plantnerf {
namespace {

// "0.05,0.1" → {0.05, 0.1}; UserError naming --alpha otherwise.
std::vector<double> ParseAlphas(const std::string& text) {
  std::vector<double> alphas;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    try {
      size_t used = 0;
      alphas.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw UserError("--alpha", "not a number", "\"" + item + "\"",
                      "comma-separated levels in (0, 1), e.g. 0.05,0.1,0.15,0.2");
    }
  }
  return alphas;
}

std::vector<conformal::PlantResiduals> ReadPlants(const std::vector<std::string>& dirs) {
  std::vector<conformal::PlantResiduals> plants;
  for (const std::string& d : dirs) plants.push_back(conformal::ReadPlantResiduals(d));
  return plants;
}

std::string Table(const std::vector<conformal::MethodEvaluation>& evaluations) {
  std::string text = fmt::format("{:<24} {:>5} {:>8} {:>9} {:>17} {:>9}\n", "method", "alpha", "q",
                                 "coverage", "per-plant min-max", "width");
  for (const auto& ev : evaluations) {
    for (const auto& r : ev.at_alpha) {
      text +=
          fmt::format("{:<24} {:>5.2f} {:>8.4g} {:>8.2f}% {:>7.2f}%-{:>6.2f}% {:>9.4g}\n",
                      ev.method.name, r.alpha, r.scale, 100 * r.coverage.pooled,
                      100 * r.coverage.min_per_plant, 100 * r.coverage.max_per_plant, r.mean_width);
    }
  }
  text += fmt::format("\n{:<24} {:>8} {:>8} {:>9}\n", "method", "ECE", "AUSE", "NLL");
  for (const auto& ev : evaluations) {
    text += fmt::format("{:<24} {:>8.4f} {:>8.4f} {:>9.3f}\n", ev.method.name, ev.reliability.ece,
                        ev.ause, ev.nll);
  }
  return text;
}

cli::CommandRunner SetupCoverage(CLI::App* app, const cli::GlobalFlags& flags) {
  struct Args {
    std::string cal;
    std::vector<std::string> cal_plants;
    std::vector<std::string> plants;
    std::string alphas = "0.05,0.1,0.15,0.2";
    double epsilon = conformal::kDefaultEpsilon;
    std::string output;
    bool trace_variances = false;
  };
  auto args = std::make_shared<Args>();
  auto* cal = app->add_option("--cal", args->cal, "Calibration store folder (plantnerf calibrate)");
  auto* cal_plants = app->add_option("--cal-plants", args->cal_plants,
                                     "Calibration plants' projects instead of a store (enables the "
                                     "calibrated U_al/U_ep baselines)");
  cal->excludes(cal_plants);
  app->add_option("--plants", args->plants, "Test plant projects (each with maps/residuals.bin)")
      ->required();
  app->add_option("--alpha", args->alphas, "Miscoverage levels, comma-separated")
      ->capture_default_str();
  app->add_option("--epsilon", args->epsilon,
                  "ε of the scores (with --cal-plants; a store has its own)")
      ->capture_default_str();
  app->add_option("-o,--output", args->output, "Also write the full evaluation as JSON here");
  app->add_flag("--trace-variances", args->trace_variances,
                "U_al and U_ep in the residual files are sums over RGB (files written before the "
                "per-channel convention; default: per-channel variances); affects the "
                "uncalibrated rows and the NLL");

  return [args, &flags]() {
    conformal::CoverageOptions options;
    options.alphas = ParseAlphas(args->alphas);
    options.epsilon = args->epsilon;
    options.trace_variances = args->trace_variances;
    std::string error;
    if (!options.IsValid(&error)) throw UserError("coverage", error);
    const std::vector<conformal::PlantResiduals> test = ReadPlants(args->plants);
    std::vector<conformal::MethodEvaluation> evaluations;
    if (!args->cal.empty()) {
      evaluations =
          conformal::EvaluateWithStore(conformal::LoadCalibrationStore(args->cal), test, options);
    } else if (!args->cal_plants.empty()) {
      evaluations = conformal::EvaluateMethods(ReadPlants(args->cal_plants), test, options);
    } else {
      throw UserError("coverage", "no calibration given", "", "--cal <store> or --cal-plants <p…>");
    }
    const Json json = conformal::EvaluationToJson(evaluations);
    if (!args->output.empty()) WriteJsonFile(args->output, json);
    cli::PrintSummary(flags, json, Table(evaluations));
    return static_cast<int>(kExitOk);
  };
}

}  // namespace
}  // namespace plantnerf

PLANTNERF_REGISTER_COMMAND(
    coverage, "coverage", "Coverage, width, ECE, AUSE, NLL of calibrated vs uncalibrated intervals",
    plantnerf::SetupCoverage);
