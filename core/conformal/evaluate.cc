#include "core/conformal/evaluate.h"

#include <cmath>

#include "core/conformal/quantile.h"
#include "core/conformal/risk_control.h"
#include "core/util/check.h"

namespace plantnerf::conformal {

namespace {

Json NumberOrInf(double v) { return std::isfinite(v) ? Json(v) : Json(v > 0 ? "inf" : "-inf"); }

std::vector<float> Concat(const std::vector<PlantResiduals>& plants, UncertaintySource source,
                          bool errors) {
  std::vector<float> out;
  for (const PlantResiduals& p : plants) {
    const std::vector<float> v = errors ? p.error : p.Uncertainty(source);
    out.insert(out.end(), v.begin(), v.end());
  }
  return out;
}

// The per-channel Gaussian variance of `source` (see CoverageOptions::trace_variances).
std::vector<float> GaussianVariance(const PlantResiduals& p, UncertaintySource source,
                                    const CoverageOptions& options) {
  std::vector<float> u = p.Uncertainty(source);
  if (options.trace_variances) {
    for (float& x : u) x /= 3.0f;
  }
  return u;
}

}  // namespace

bool CoverageOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (alphas.empty()) return fail("at least one alpha is needed");
  for (double a : alphas) {
    if (!(a > 0.0 && a < 1.0)) return fail(fmt::format("alpha must be in (0, 1), got {}", a));
  }
  if (!std::isfinite(epsilon) || epsilon <= 0.0 || epsilon > 1.0) {
    return fail(fmt::format("epsilon must be in (0, 1], got {}", epsilon));
  }
  return true;
}

namespace {

// One method on the test plants, given how it maps α to a scale.
MethodEvaluation EvaluateOne(const IntervalMethod& method, const ScaleForAlpha& scale,
                             const std::vector<PlantResiduals>& test,
                             const std::vector<float>& test_errors,
                             const CoverageOptions& options) {
  MethodEvaluation ev;
  ev.method = method;
  // Uncalibrated rows read U as a Gaussian per-channel variance; calibrated rows use U as given.
  const bool gaussian = method.calibration == Calibration::kNone;
  std::vector<PlantScores> test_scores;
  std::vector<float> test_u, gaussian_u;
  for (const PlantResiduals& p : test) {
    const std::vector<float> u = p.Uncertainty(method.source);
    const std::vector<float> g = GaussianVariance(p, method.source, options);
    const std::vector<float>& used = gaussian ? g : u;
    test_scores.push_back({p.plant, ScoresFromErrors(p.error, used, options.epsilon, p.plant)});
    test_u.insert(test_u.end(), used.begin(), used.end());
    gaussian_u.insert(gaussian_u.end(), g.begin(), g.end());
  }
  const std::vector<float> pooled_test = PooledScores(test_scores);
  for (double alpha : options.alphas) {
    MethodAtAlpha r;
    r.alpha = alpha;
    r.scale = scale(alpha);
    r.coverage = ComputeCoverage(test_scores, r.scale);
    r.mean_width = MeanIntervalWidth(test_u, r.scale, options.epsilon);
    ev.at_alpha.push_back(std::move(r));
  }
  ev.reliability = ComputeReliability(pooled_test, scale);
  ev.ause = ComputeSparsification(test_errors, test_u).ause;
  ev.nll = GaussianNll(test_errors, gaussian_u, options.epsilon);
  return ev;
}

// Validates options and test plants; returns the pooled test errors.
std::vector<float> PrepareTest(const std::vector<PlantResiduals>& test,
                               const CoverageOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("coverage options", error);
  if (test.empty()) throw UserError("test plants", "none given", "0", ">= 1 plant");
  for (const PlantResiduals& p : test) p.Validate(p.plant);
  std::vector<float> test_errors = Concat(test, UncertaintySource::kTotal, true);
  if (test_errors.empty()) throw UserError("test plants", "no rays", "0", ">= 1 ray");
  return test_errors;
}

}  // namespace

std::vector<MethodEvaluation> EvaluateMethods(const std::vector<PlantResiduals>& calibration,
                                              const std::vector<PlantResiduals>& test,
                                              const CoverageOptions& options,
                                              const std::vector<IntervalMethod>& methods) {
  const std::vector<float> test_errors = PrepareTest(test, options);
  if (calibration.empty()) throw UserError("calibration plants", "none given", "0", ">= 1 plant");
  for (const PlantResiduals& p : calibration) p.Validate(p.plant);
  std::vector<MethodEvaluation> out;
  for (const IntervalMethod& method : methods) {
    const std::vector<PlantScores> cal_scores =
        ScoresOfPlants(calibration, method.source, options.epsilon);
    ConformalQuantile quantile;
    PlantRiskControl risk;
    if (method.calibration == Calibration::kConformal) {
      quantile = ConformalQuantile(PooledScores(cal_scores), "calibration scores");
    } else if (method.calibration == Calibration::kPlantRisk) {
      risk = PlantRiskControl(cal_scores);
    }
    const ScaleForAlpha scale = [&](double alpha) {
      switch (method.calibration) {
        case Calibration::kConformal:
          return quantile.Quantile(alpha);
        case Calibration::kPlantRisk:
          return risk.Threshold(alpha);
        case Calibration::kNone:
          break;
      }
      return UncalibratedScale(alpha);
    };
    out.push_back(EvaluateOne(method, scale, test, test_errors, options));
  }
  return out;
}

std::vector<MethodEvaluation> EvaluateWithStore(const CalibrationStore& store,
                                                const std::vector<PlantResiduals>& test,
                                                const CoverageOptions& options) {
  CoverageOptions opts = options;
  opts.epsilon = store.metadata.epsilon;  // scores must be computed as the store's were
  const std::vector<float> test_errors = PrepareTest(test, opts);
  const UncertaintySource source = store.metadata.source;
  const std::string suffix =
      source == UncertaintySource::kTotal ? "" : "_" + std::string(UncertaintySourceName(source));
  const ConformalQuantile quantile = store.Quantile();
  const PlantRiskControl risk = store.RiskControl();
  std::vector<MethodEvaluation> out;
  out.push_back(EvaluateOne(
      {"conformal" + suffix, source, Calibration::kConformal},
      [&](double a) { return quantile.Quantile(a); }, test, test_errors, opts));
  out.push_back(EvaluateOne(
      {"conformal_plant" + suffix, source, Calibration::kPlantRisk},
      [&](double a) { return risk.Threshold(a); }, test, test_errors, opts));
  for (const IntervalMethod& m : StandardMethods()) {
    if (m.calibration != Calibration::kNone) continue;
    out.push_back(EvaluateOne(
        m, [](double a) { return UncalibratedScale(a); }, test, test_errors, opts));
  }
  return out;
}

std::vector<StratumCoverage> EvaluateStrataWithStore(const CalibrationStore& store,
                                                     const std::vector<StratifiedResiduals>& test,
                                                     const CoverageOptions& options) {
  std::vector<StratumCoverage> out;
  if (!AllHaveStrata(test)) return out;
  const double eps = store.metadata.epsilon;
  const UncertaintySource source = store.metadata.source;
  for (const std::string& name : store.StratumNames()) {
    const CalibrationStratum s = ParseStratum(name, "calibration store stratum");
    const ConformalQuantile q = store.StratumQuantile(name);
    if (s != CalibrationStratum::kAll) {
      out.push_back(EvaluateStratum(name, q, SelectStratumOfPlants(test, s), options.alphas, eps,
                                    source));
      continue;
    }
    for (CalibrationStratum t : {CalibrationStratum::kPlant, CalibrationStratum::kBackground}) {
      out.push_back(EvaluateStratum(std::string(StratumName(t)) + "_pooled_q", q,
                                    SelectStratumOfPlants(test, t), options.alphas, eps, source));
    }
  }
  return out;
}

Json EvaluationToJson(const std::vector<MethodEvaluation>& evaluations) {
  Json methods = Json::array();
  for (const MethodEvaluation& ev : evaluations) {
    Json m;
    m["method"] = ev.method.name;
    m["uncertainty"] = std::string(UncertaintySourceName(ev.method.source));
    m["calibration"] = ev.method.calibration == Calibration::kNone        ? "none"
                       : ev.method.calibration == Calibration::kConformal ? "conformal"
                                                                          : "plant_risk";
    m["ece"] = ev.reliability.ece;
    m["ause"] = ev.ause;
    m["nll"] = ev.nll;
    Json rows = Json::array();
    for (const MethodAtAlpha& r : ev.at_alpha) {
      Json row;
      row["alpha"] = r.alpha;
      row["scale"] = NumberOrInf(r.scale);
      row["coverage_pooled"] = r.coverage.pooled;
      row["coverage_mean_per_plant"] = r.coverage.mean_per_plant;
      row["coverage_min_per_plant"] = r.coverage.min_per_plant;
      row["coverage_max_per_plant"] = r.coverage.max_per_plant;
      Json per_plant = Json::object();
      for (size_t i = 0; i < r.coverage.plants.size(); ++i) {
        per_plant[r.coverage.plants[i]] = r.coverage.per_plant[i];
      }
      row["coverage_per_plant"] = per_plant;
      row["mean_width"] = NumberOrInf(r.mean_width);
      rows.push_back(row);
    }
    m["at_alpha"] = rows;
    m["reliability"] = {{"nominal", ev.reliability.nominal},
                        {"empirical", ev.reliability.empirical}};
    methods.push_back(m);
  }
  return Json{{"methods", methods}};
}

}  // namespace plantnerf::conformal
