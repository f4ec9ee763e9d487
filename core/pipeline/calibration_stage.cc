#include "core/pipeline/calibration_stage.h"

#include <algorithm>

#include <fmt/format.h>

#include "core/util/logging.h"

namespace plantnerf::pipeline {
namespace fs = std::filesystem;

bool CalibrationStageOptions::IsValid(std::string*) const { return true; }

Json CalibrationStageOptions::ToJson() const {
  return {{"store", store.empty() ? std::string() : fs::absolute(store).lexically_normal().string()}};
}

Json CalibrationStageSummary::ToJson() const {
  return {{"store", store.string()},
          {"installed", installed.string()},
          {"calibration", store.empty() ? Json() : calibration.ToJson()},
          {"message", message}};
}

fs::path ProjectCalibrationDir(const fs::path& project) { return project / "calibration"; }

CalibrationStageSummary RunCalibrationStage(const fs::path& project,
                                            const CalibrationStageOptions& options) {
  CalibrationStageSummary summary;
  const fs::path installed = ProjectCalibrationDir(project);
  if (options.store.empty()) {
    std::error_code ec;
    fs::remove_all(installed, ec);
    summary.message = "no calibration store (--calibration DIR): intervals and the mesh filter are off";
    return summary;
  }
  const conformal::CalibrationStore store = conformal::LoadCalibrationStore(options.store);
  summary.store = options.store;
  summary.installed = installed;
  if (fs::absolute(options.store).lexically_normal() != fs::absolute(installed).lexically_normal()) {
    conformal::SaveCalibrationStore(store, installed);
  }
  summary.calibration = conformal::SummarizeCalibration(store);
  summary.message = fmt::format("calibration store {} ({} plants, n = {}) installed in {}",
                                options.store.string(), store.metadata.plants.size(),
                                store.metadata.n, installed.string());
  return summary;
}

StageSpec MakeCalibrationStage(const fs::path& project, const CalibrationStageOptions& options) {
  std::vector<fs::path> inputs;
  std::vector<fs::path> outputs;
  if (!options.store.empty()) {
    inputs.push_back(options.store);
    outputs.push_back(ProjectCalibrationDir(project) / "calibration.json");
  }
  return MakeStage("calibration", options, inputs, outputs, [project, options](const StageContext&) {
    return RunCalibrationStage(project, options);
  });
}

conformal::PlantResiduals ReadPlantResidualsArgument(const fs::path& path) {
  if (fs::is_regular_file(path)) {
    const fs::path plant_dir = path.parent_path().parent_path();
    const std::string name =
        plant_dir.filename().empty() ? path.stem().string() : plant_dir.filename().string();
    return conformal::ReadResidualFile(path, name);
  }
  return conformal::ReadPlantResiduals(path);
}

conformal::StratifiedResiduals ReadStratifiedResidualsArgument(const fs::path& path) {
  if (fs::is_regular_file(path)) {
    const fs::path plant_dir = path.parent_path().parent_path();
    const std::string name =
        plant_dir.filename().empty() ? path.stem().string() : plant_dir.filename().string();
    return conformal::ToStratified(conformal::ReadResidualFileData(path, name));
  }
  return conformal::ToStratified(conformal::ReadPlantResidualData(path));
}

conformal::CalibrationSummary CalibrateFromPlants(const std::vector<fs::path>& plants,
                                                  const conformal::CalibrationOptions& options,
                                                  const fs::path& output) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("calibrate", error);
  std::vector<fs::path> seen;  // `--plants p p` would count the same plant twice
  for (const fs::path& p : plants) {
    std::error_code ec;
    const fs::path canonical = fs::weakly_canonical(p, ec);
    const fs::path key = ec ? p.lexically_normal() : canonical;
    if (std::find(seen.begin(), seen.end(), key) != seen.end()) {
      throw UserError("--plants", "the same plant is given twice", p.string(), "each plant once");
    }
    seen.push_back(key);
  }
  std::vector<conformal::StratifiedResiduals> residuals;
  std::vector<std::string> unmasked;  // plants without plant flags
  for (const fs::path& p : plants) {
    residuals.push_back(ReadStratifiedResidualsArgument(p));
    const conformal::StratifiedResiduals& r = residuals.back();
    if (!r.HasStrata()) unmasked.push_back(r.residuals.plant);
    LogInfo("calibration plant {}: {} rays{}", r.residuals.plant, r.residuals.size(),
            r.HasStrata() ? fmt::format(" ({} plant rays)",
                                        std::count(r.plant.begin(), r.plant.end(), uint8_t{1}))
                          : " (no plant mask)");
  }
  using conformal::CalibrationStratum;
  CalibrationStratum main = options.calibrate_on;
  std::string note;
  if (main != CalibrationStratum::kAll && !unmasked.empty()) {
    std::string names;
    for (const std::string& n : unmasked) names += (names.empty() ? "" : ", ") + n;
    note = fmt::format("pooled over all rays: no plant mask for {}", names);
    LogWarning("calibrate: --calibrate-on {} needs plant masks; {} (calibrating on all rays, "
               "as before masks)",
               conformal::StratumName(main), note);
    main = CalibrationStratum::kAll;
  }
  auto scores_of = [&](CalibrationStratum s) {
    std::vector<conformal::PlantScores> scores;
    for (size_t i = 0; i < residuals.size(); ++i) {
      const conformal::PlantResiduals part = conformal::SelectStratum(residuals[i], s);
      scores.push_back(part.Scores(options.source, options.epsilon, plants[i].string()));
    }
    return scores;
  };
  conformal::CalibrationStore store = conformal::BuildCalibrationStore(
      scores_of(main), options, std::string(conformal::StratumName(main)));
  store.metadata.note = note;
  if (main != CalibrationStratum::kAll) {
    const CalibrationStratum other = main == CalibrationStratum::kPlant
                                         ? CalibrationStratum::kBackground
                                         : CalibrationStratum::kPlant;
    conformal::AddStratum(&store, std::string(conformal::StratumName(other)), scores_of(other));
  } else if (note.empty() && unmasked.empty()) {
    store.metadata.note = "pooled over all rays (--calibrate-on all)";
  }
  conformal::SaveCalibrationStore(store, output);
  return conformal::SummarizeCalibration(store);
}

std::string CalibrationReport(const conformal::CalibrationSummary& summary, const fs::path& output) {
  std::string text = summary.message + "\n";
  for (size_t i = 0; i < summary.alphas.size(); ++i) {
    text += fmt::format("  alpha {:.2f}: q̂ = {:.4g}   plant-level λ̂ = {:.4g}", summary.alphas[i],
                        summary.q_hat[i], summary.plant_threshold[i]);
    for (size_t s = 1; s < summary.strata.size(); ++s) {
      text += fmt::format("   q̂[{}] = {:.4g}", summary.strata[s], summary.strata_q_hat[s][i]);
    }
    text += "\n";
  }
  text += fmt::format("  calibrated on: {} rays{}\n", summary.stratum,
                      summary.note.empty() ? "" : " — " + summary.note);
  text += fmt::format("store written to {}", output.string());
  return text;
}

}  // namespace plantnerf::pipeline
