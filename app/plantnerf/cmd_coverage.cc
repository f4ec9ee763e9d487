// `plantnerf coverage --cal cal/ --plants <p3> … [--alpha 0.05,0.1,0.15,0.2] [-o coverage.json]`
// or `--cal-plants <p1> <p2> …` instead of --cal: coverage (pooled and per plant), mean interval
// width, ECE, AUSE and NLL of conformal vs uncalibrated MC-Dropout (and the aleatoric-only /
// epistemic-only baselines) on the test plants' maps/residuals.bin (core/conformal). When the
// plants have plant flags (masks, or synth region labels), the method table is on the rays of
// the calibration stratum (a store's own, or `--calibrate-on` with --cal-plants: plant by
// default), and a strata table gives plant and background coverage, each under its own q̂
// (Mondrian) and under one pooled q̂, pooled over the test plants and per plant.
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

std::vector<conformal::StratifiedResiduals> ReadPlants(const std::vector<std::string>& dirs) {
  std::vector<conformal::StratifiedResiduals> plants;
  for (const std::string& d : dirs) {
    plants.push_back(conformal::ToStratified(conformal::ReadPlantResidualData(d)));
  }
  return plants;
}

std::string StrataTable(const std::vector<conformal::StratumCoverage>& strata) {
  if (strata.empty()) return "";
  std::string text = fmt::format("\n{:<22} {:>5} {:>9} {:>9} {:>8} {:>9} {:>17}\n", "stratum",
                                 "alpha", "cal rays", "test rays", "q", "coverage",
                                 "per-plant min-max");
  for (const auto& s : strata) {
    for (size_t i = 0; i < s.alphas.size(); ++i) {
      const auto& c = s.coverage[i];
      text += fmt::format("{:<22} {:>5.2f} {:>9} {:>9} {:>8.4g} {:>8.2f}% {:>7.2f}%-{:>6.2f}%\n",
                          s.stratum, s.alphas[i], s.calibration_rays, s.test_rays, s.q_hat[i],
                          100 * c.pooled, 100 * c.min_per_plant, 100 * c.max_per_plant);
    }
  }
  return text;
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
    std::string calibrate_on = "plant";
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
  app->add_option("--calibrate-on", args->calibrate_on,
                  "With --cal-plants and plant masks: the rays that calibrate and are tested in "
                  "the method table (plant, all or background); the strata table has both")
      ->check(CLI::IsMember({"plant", "all", "background"}))
      ->capture_default_str();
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
    using conformal::CalibrationStratum;
    const std::vector<conformal::StratifiedResiduals> test = ReadPlants(args->plants);
    std::vector<conformal::MethodEvaluation> evaluations;
    std::vector<conformal::StratumCoverage> strata;
    std::string stratum = "all";
    std::string note;
    if (!args->cal.empty()) {
      const conformal::CalibrationStore store = conformal::LoadCalibrationStore(args->cal);
      std::vector<conformal::PlantResiduals> method_test = conformal::ResidualsOf(test);
      if (store.metadata.stratum != "all") {
        if (conformal::AllHaveStrata(test)) {
          stratum = store.metadata.stratum;
          method_test = conformal::SelectStratumOfPlants(
              test, conformal::ParseStratum(stratum, "calibration store stratum"));
        } else {
          note = fmt::format("the store is calibrated on {} rays but a test plant has no plant "
                             "mask: the method table is on all its rays",
                             store.metadata.stratum);
        }
      } else if (!store.metadata.note.empty()) {
        note = store.metadata.note;
      }
      evaluations = conformal::EvaluateWithStore(store, method_test, options);
      strata = conformal::EvaluateStrataWithStore(store, test, options);
    } else if (!args->cal_plants.empty()) {
      const std::vector<conformal::StratifiedResiduals> cal = ReadPlants(args->cal_plants);
      const CalibrationStratum on = conformal::ParseStratum(args->calibrate_on, "--calibrate-on");
      const bool masked = conformal::AllHaveStrata(cal) && conformal::AllHaveStrata(test);
      if (masked) {
        strata = conformal::EvaluatePlantBackgroundStrata(cal, test, options.alphas,
                                                          options.epsilon);
        const auto pooled =
            conformal::EvaluatePooledOnStrata(cal, test, options.alphas, options.epsilon);
        strata.insert(strata.end(), pooled.begin(), pooled.end());
      }
      if (masked && on != CalibrationStratum::kAll) {
        stratum = std::string(conformal::StratumName(on));
        evaluations = conformal::EvaluateMethods(conformal::SelectStratumOfPlants(cal, on),
                                                 conformal::SelectStratumOfPlants(test, on),
                                                 options);
      } else {
        if (!masked) note = "no plant masks on every plant: pooled over all rays";
        evaluations = conformal::EvaluateMethods(conformal::ResidualsOf(cal),
                                                 conformal::ResidualsOf(test), options);
      }
    } else {
      throw UserError("coverage", "no calibration given", "", "--cal <store> or --cal-plants <p…>");
    }
    Json json = conformal::EvaluationToJson(evaluations);
    json["stratum"] = stratum;
    json["note"] = note;
    json["strata"] = conformal::StrataToJson(strata);
    if (!args->output.empty()) WriteJsonFile(args->output, json);
    const std::string header = fmt::format("methods on {} rays{}\n", stratum,
                                           note.empty() ? "" : " (" + note + ")");
    cli::PrintSummary(flags, json, header + Table(evaluations) + StrataTable(strata));
    return static_cast<int>(kExitOk);
  };
}

}  // namespace
}  // namespace plantnerf

PLANTNERF_REGISTER_COMMAND(
    coverage, "coverage", "Coverage, width, ECE, AUSE, NLL of calibrated vs uncalibrated intervals",
    plantnerf::SetupCoverage);
