#include "core/conformal/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>

#include "core/conformal/interval.h"
#include "core/conformal/quantile.h"
#include "core/util/check.h"

namespace plantnerf::conformal {

namespace {

int64_t CountCovered(std::span<const float> scores, double q) {
  int64_t covered = 0;
  for (float s : scores) covered += static_cast<double>(s) <= q ? 1 : 0;
  return covered;
}

}  // namespace

double Coverage(std::span<const float> scores, double q) {
  if (scores.empty()) return 0.0;
  return static_cast<double>(CountCovered(scores, q)) / static_cast<double>(scores.size());
}

CoverageCurve::CoverageCurve(std::vector<float> scores, const std::string& where)
    : sorted_(std::move(scores)) {
  ValidateScores(sorted_, where);
  std::sort(sorted_.begin(), sorted_.end());
}

double CoverageCurve::At(double q) const {
  if (sorted_.empty()) return 0.0;
  const auto it = std::upper_bound(sorted_.begin(), sorted_.end(), q,
                                   [](double v, float s) { return v < static_cast<double>(s); });
  return static_cast<double>(it - sorted_.begin()) / static_cast<double>(sorted_.size());
}

CoverageReport ComputeCoverage(const std::vector<PlantScores>& test_plants, double q) {
  CoverageReport report;
  int64_t covered = 0;
  for (const PlantScores& p : test_plants) {
    const int64_t plant_covered = CountCovered(p.scores, q);
    report.plants.push_back(p.plant);
    report.per_plant.push_back(
        p.scores.empty() ? 0.0 : static_cast<double>(plant_covered) / p.scores.size());
    covered += plant_covered;
    report.num_rays += static_cast<int64_t>(p.scores.size());
  }
  if (report.num_rays > 0) report.pooled = static_cast<double>(covered) / report.num_rays;
  if (!report.per_plant.empty()) {
    report.mean_per_plant = std::accumulate(report.per_plant.begin(), report.per_plant.end(), 0.0) /
                            report.per_plant.size();
    report.min_per_plant = *std::min_element(report.per_plant.begin(), report.per_plant.end());
    report.max_per_plant = *std::max_element(report.per_plant.begin(), report.per_plant.end());
  }
  return report;
}

double MeanIntervalWidth(std::span<const float> u, double q, double epsilon) {
  if (u.empty()) return 0.0;
  if (std::isinf(q) && q > 0) return std::numeric_limits<double>::infinity();
  double sum = 0.0;
  for (float v : u) sum += HalfWidth(q, v, epsilon);
  return 2.0 * sum / static_cast<double>(u.size());
}

std::vector<double> ConfidenceLevels() {
  std::vector<double> levels;
  for (int i = 1; i <= 99; ++i) levels.push_back(i / 100.0);
  return levels;
}

ReliabilityCurve ComputeReliability(std::span<const float> test_scores,
                                    const ScaleForAlpha& scale) {
  std::vector<float> sorted(test_scores.begin(), test_scores.end());
  std::sort(sorted.begin(), sorted.end());
  ReliabilityCurve curve;
  curve.nominal = ConfidenceLevels();
  double sum = 0.0;
  for (double c : curve.nominal) {
    const double q = scale(1.0 - c);
    double emp = 0.0;
    if (!sorted.empty()) {
      const auto it = std::upper_bound(sorted.begin(), sorted.end(), q, [](double v, float s) {
        return v < static_cast<double>(s);
      });
      emp = static_cast<double>(it - sorted.begin()) / static_cast<double>(sorted.size());
    }
    curve.empirical.push_back(emp);
    sum += std::abs(c - emp);
  }
  curve.ece = sum / static_cast<double>(curve.nominal.size());
  return curve;
}

namespace {

// RMSE of the rays kept after removing the first `removed` rays of `order`, for each step.
std::vector<double> RemovalCurve(std::span<const float> errors, const std::vector<int64_t>& order,
                                 const std::vector<int64_t>& removed_counts) {
  const int64_t n = static_cast<int64_t>(order.size());
  // suffix[i] = Σ_{r ≥ i} e²_{order[r]}: the squared error still kept after removing i rays.
  std::vector<double> suffix(n + 1, 0.0);
  for (int64_t r = n - 1; r >= 0; --r) {
    const double e = errors[order[r]];
    suffix[r] = suffix[r + 1] + e * e;
  }
  std::vector<double> curve;
  for (int64_t removed : removed_counts) {
    const int64_t kept = n - removed;
    curve.push_back(std::sqrt(std::max(0.0, suffix[removed]) / static_cast<double>(kept)));
  }
  return curve;
}

}  // namespace

SparsificationCurve ComputeSparsification(std::span<const float> errors,
                                          std::span<const float> uncertainty, int steps) {
  THROW_CHECK_EQ(errors.size(), uncertainty.size());
  THROW_CHECK_GE(errors.size(), 1u);
  THROW_CHECK_GE(steps, 1);
  const int64_t n = static_cast<int64_t>(errors.size());
  SparsificationCurve curve;
  std::vector<int64_t> removed_counts;
  for (int i = 0; i < steps; ++i) {
    const double f = static_cast<double>(i) / steps;
    curve.fraction_removed.push_back(f);
    // floor(f·n), computed exactly in integers; never removes every ray.
    removed_counts.push_back(std::min<int64_t>(n - 1, (static_cast<int64_t>(i) * n) / steps));
  }
  std::vector<int64_t> by_u(n);
  std::iota(by_u.begin(), by_u.end(), 0);
  std::vector<int64_t> by_e = by_u;
  std::stable_sort(by_u.begin(), by_u.end(),
                   [&](int64_t a, int64_t b) { return uncertainty[a] > uncertainty[b]; });
  std::stable_sort(by_e.begin(), by_e.end(),
                   [&](int64_t a, int64_t b) { return errors[a] > errors[b]; });
  curve.by_uncertainty = RemovalCurve(errors, by_u, removed_counts);
  curve.oracle = RemovalCurve(errors, by_e, removed_counts);
  double area = 0.0;
  for (int i = 0; i < steps; ++i) area += curve.by_uncertainty[i] - curve.oracle[i];
  curve.ause = area / steps;
  return curve;
}

double GaussianNll(std::span<const float> errors, std::span<const float> u, double epsilon) {
  THROW_CHECK_EQ(errors.size(), u.size());
  if (errors.empty()) return 0.0;
  double sum = 0.0;
  for (size_t j = 0; j < errors.size(); ++j) {
    const double var = std::max(0.0, static_cast<double>(u[j])) + epsilon;
    const double e = errors[j];
    sum += e * e / (2.0 * var) + 1.5 * std::log(2.0 * std::numbers::pi * var);
  }
  return sum / static_cast<double>(errors.size());
}

}  // namespace plantnerf::conformal
