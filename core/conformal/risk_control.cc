#include "core/conformal/risk_control.h"

#include <algorithm>
#include <limits>
#include <utility>

#include "core/conformal/quantile.h"
#include "core/util/check.h"

namespace plantnerf::conformal {

PlantRiskControl::PlantRiskControl(const std::vector<PlantScores>& plants) {
  num_plants_ = static_cast<int>(plants.size());
  if (plants.empty()) return;
  // (score, weight): a ray of plant i removes 1/(n_p · n_i) from R̂ once λ reaches its score.
  std::vector<std::pair<float, double>> events;
  for (const PlantScores& p : plants) {
    if (p.scores.empty()) {
      throw UserError(p.plant, "calibration plant has no scores", "0 rays", "at least one ray");
    }
    ValidateScores(p.scores, p.plant);
    const double w = 1.0 / (static_cast<double>(num_plants_) * p.scores.size());
    for (float s : p.scores) events.emplace_back(s, w);
  }
  std::sort(events.begin(), events.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  // Accumulate removed mass in sorted order (deterministic), one entry per distinct score.
  double removed = 0.0;
  for (size_t i = 0; i < events.size();) {
    const float v = events[i].first;
    while (i < events.size() && events[i].first == v) removed += events[i++].second;
    values_.push_back(v);
    risk_.push_back(std::max(0.0, 1.0 - removed));
  }
  risk_.back() = 0.0;  // every ray is covered at the largest score (exactly; no rounding residue)
}

double PlantRiskControl::Threshold(double alpha) const {
  ValidateAlpha(alpha, "alpha");
  if (!IsFeasible(alpha)) return std::numeric_limits<double>::infinity();
  const double np = num_plants_;
  // n_p/(n_p+1)·R̂ + 1/(n_p+1) ≤ α  ⇔  R̂ ≤ (α(n_p+1) − 1)/n_p.
  const double target = (alpha * (np + 1.0) - 1.0) / np + 1e-12;
  // First index with risk ≤ target (risk_ is non-increasing).
  const auto it =
      std::partition_point(risk_.begin(), risk_.end(), [&](double r) { return r > target; });
  THROW_CHECK(it != risk_.end());
  return static_cast<double>(values_[static_cast<size_t>(it - risk_.begin())]);
}

bool PlantRiskControl::IsFeasible(double alpha) const {
  ValidateAlpha(alpha, "alpha");
  if (num_plants_ == 0) return false;
  return alpha * (num_plants_ + 1.0) - 1.0 >= -1e-12;
}

double PlantRiskControl::EmpiricalRisk(double lambda) const {
  if (num_plants_ == 0) return 1.0;
  // Last distinct value ≤ λ.
  const auto it = std::upper_bound(values_.begin(), values_.end(), lambda,
                                   [](double l, float v) { return l < static_cast<double>(v); });
  if (it == values_.begin()) return 1.0;
  return risk_[static_cast<size_t>(it - values_.begin()) - 1];
}

double MissFraction(const std::vector<float>& scores, double q) {
  if (scores.empty()) return 0.0;
  int64_t miss = 0;
  for (float s : scores) miss += static_cast<double>(s) > q ? 1 : 0;
  return static_cast<double>(miss) / scores.size();
}

}  // namespace plantnerf::conformal
