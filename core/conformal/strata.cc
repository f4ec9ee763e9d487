#include "core/conformal/strata.h"

#include <cmath>

#include "core/util/check.h"

namespace plantnerf::conformal {

namespace {

Json NumberOrInf(double v) { return std::isfinite(v) ? Json(v) : Json(v > 0 ? "inf" : "-inf"); }

void RequireStrata(const std::vector<StratifiedResiduals>& plants);

}  // namespace

std::string_view StratumName(CalibrationStratum stratum) {
  switch (stratum) {
    case CalibrationStratum::kAll:
      return "all";
    case CalibrationStratum::kPlant:
      return "plant";
    case CalibrationStratum::kBackground:
      return "background";
  }
  return "all";
}

CalibrationStratum ParseStratum(std::string_view name, const std::string& where) {
  if (name == "all") return CalibrationStratum::kAll;
  if (name == "plant") return CalibrationStratum::kPlant;
  if (name == "background") return CalibrationStratum::kBackground;
  throw UserError(where, "unknown calibration stratum", std::string(name),
                  "\"plant\", \"all\" or \"background\"");
}

std::vector<uint8_t> PlantFlagsOf(const ResidualFileData& data) {
  if (!data.plant.empty()) return data.plant;
  std::vector<uint8_t> flags;
  flags.reserve(data.regions.size());
  for (uint8_t label : data.regions) flags.push_back(label > 0 ? 1 : 0);
  return flags;
}

StratifiedResiduals ToStratified(ResidualFileData data) {
  StratifiedResiduals s;
  s.plant = PlantFlagsOf(data);
  s.residuals = std::move(data.residuals);
  return s;
}

PlantResiduals SelectStratum(const StratifiedResiduals& r, CalibrationStratum stratum) {
  if (stratum == CalibrationStratum::kAll) return r.residuals;
  THROW_CHECK(r.HasStrata());
  const uint8_t want = stratum == CalibrationStratum::kPlant ? 1 : 0;
  PlantResiduals out;
  out.plant = r.residuals.plant;
  for (size_t j = 0; j < r.residuals.size(); ++j) {
    if (r.plant[j] != want) continue;
    out.error.push_back(r.residuals.error[j]);
    out.u_al.push_back(r.residuals.u_al[j]);
    out.u_ep.push_back(r.residuals.u_ep[j]);
  }
  return out;
}

Json StratumCoverage::ToJson() const {
  Json at = Json::array();
  for (size_t i = 0; i < alphas.size(); ++i) {
    const CoverageReport& c = coverage[i];
    Json per_plant = Json::array();
    for (size_t p = 0; p < c.plants.size(); ++p) {
      per_plant.push_back({{"plant", c.plants[p]}, {"coverage", c.per_plant[p]}});
    }
    at.push_back({{"alpha", alphas[i]},
                  {"q_hat", NumberOrInf(q_hat[i])},
                  {"coverage", c.pooled},
                  {"mean_per_plant", c.mean_per_plant},
                  {"min_per_plant", c.min_per_plant},
                  {"max_per_plant", c.max_per_plant},
                  {"mean_width", NumberOrInf(mean_width[i])},
                  {"per_plant", per_plant}});
  }
  return {{"stratum", stratum},
          {"calibration_rays", calibration_rays},
          {"test_rays", test_rays},
          {"at_alpha", at}};
}

StratumCoverage EvaluateStratum(const std::string& name, const ConformalQuantile& q,
                                const std::vector<PlantResiduals>& test,
                                const std::vector<double>& alphas, double epsilon,
                                UncertaintySource source) {
  ValidateEpsilon(epsilon, "strata: epsilon");
  StratumCoverage out;
  out.stratum = name;
  out.calibration_rays = q.n();
  out.alphas = alphas;
  std::vector<PlantScores> scores;
  std::vector<float> u_all;
  for (const PlantResiduals& r : test) {
    if (r.size() == 0) continue;
    scores.push_back(r.Scores(source, epsilon, r.plant));
    const std::vector<float> u = r.Uncertainty(source);
    u_all.insert(u_all.end(), u.begin(), u.end());
    out.test_rays += static_cast<int64_t>(r.size());
  }
  for (double a : alphas) {
    ValidateAlpha(a, "strata: alpha");
    const double qa = q.Quantile(a);
    out.q_hat.push_back(qa);
    out.coverage.push_back(ComputeCoverage(scores, qa));
    out.mean_width.push_back(MeanIntervalWidth(u_all, qa, epsilon));
  }
  return out;
}

std::vector<StratumCoverage> EvaluatePlantBackgroundStrata(
    const std::vector<StratifiedResiduals>& calibration,
    const std::vector<StratifiedResiduals>& test, const std::vector<double>& alphas,
    double epsilon, UncertaintySource source) {
  RequireStrata(calibration);
  RequireStrata(test);
  std::vector<StratumCoverage> out;
  for (CalibrationStratum s : {CalibrationStratum::kPlant, CalibrationStratum::kBackground}) {
    std::vector<float> cal;
    for (const StratifiedResiduals& r : calibration) {
      const PlantResiduals part = SelectStratum(r, s);
      const std::vector<float> sc = part.Scores(source, epsilon, part.plant).scores;
      cal.insert(cal.end(), sc.begin(), sc.end());
    }
    std::vector<PlantResiduals> parts;
    for (const StratifiedResiduals& r : test) parts.push_back(SelectStratum(r, s));
    out.push_back(EvaluateStratum(std::string(StratumName(s)),
                                  ConformalQuantile(std::move(cal), "calibration"), parts, alphas,
                                  epsilon, source));
  }
  return out;
}

namespace {

void RequireStrata(const std::vector<StratifiedResiduals>& plants) {
  for (const StratifiedResiduals& r : plants) {
    if (!r.HasStrata()) {
      throw UserError(r.residuals.plant, "no plant flags (no masks, no region labels)",
                      "a residual file without them", "residuals.bin version 2 or 3");
    }
  }
}

}  // namespace

std::vector<StratumCoverage> EvaluatePooledOnStrata(
    const std::vector<StratifiedResiduals>& calibration,
    const std::vector<StratifiedResiduals>& test, const std::vector<double>& alphas,
    double epsilon, UncertaintySource source) {
  RequireStrata(calibration);
  RequireStrata(test);
  std::vector<float> cal;
  for (const StratifiedResiduals& r : calibration) {
    const std::vector<float> sc = r.residuals.Scores(source, epsilon, r.residuals.plant).scores;
    cal.insert(cal.end(), sc.begin(), sc.end());
  }
  const ConformalQuantile q(std::move(cal), "calibration");
  std::vector<StratumCoverage> out;
  for (CalibrationStratum s : {CalibrationStratum::kPlant, CalibrationStratum::kBackground}) {
    out.push_back(EvaluateStratum(std::string(StratumName(s)) + "_pooled_q", q,
                                  SelectStratumOfPlants(test, s), alphas, epsilon, source));
  }
  return out;
}

bool AllHaveStrata(const std::vector<StratifiedResiduals>& plants) {
  for (const StratifiedResiduals& r : plants) {
    if (!r.HasStrata()) return false;
  }
  return true;
}

std::vector<PlantResiduals> ResidualsOf(const std::vector<StratifiedResiduals>& plants) {
  std::vector<PlantResiduals> out;
  for (const StratifiedResiduals& r : plants) out.push_back(r.residuals);
  return out;
}

std::vector<PlantResiduals> SelectStratumOfPlants(const std::vector<StratifiedResiduals>& plants,
                                                  CalibrationStratum stratum) {
  std::vector<PlantResiduals> out;
  for (const StratifiedResiduals& r : plants) out.push_back(SelectStratum(r, stratum));
  return out;
}

Json StrataToJson(const std::vector<StratumCoverage>& strata) {
  Json j = Json::array();
  for (const StratumCoverage& s : strata) j.push_back(s.ToJson());
  return j;
}

}  // namespace plantnerf::conformal
