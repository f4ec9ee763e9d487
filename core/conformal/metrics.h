// Calibration metrics (the same definitions are in docs/metrics.md).
//
// Conventions: an interval at scale q for a ray with colour error e = ‖ĉ − c‖ and uncertainty U
// covers the truth when e ≤ q·sqrt(U + ε), i.e. when the ray's score s = e/sqrt(U + ε) is ≤ q.
// U is a variance per colour channel.
#pragma once

#include <functional>
#include <span>
#include <string>
#include <vector>

#include "core/conformal/scores.h"

namespace plantnerf::conformal {

// Empirical coverage: the fraction of scores with s ≤ q (1 for q = +∞; 0 for no scores).
double Coverage(std::span<const float> scores, double q);

// Empirical coverage of one fixed set of scores at any scale q in O(log n) (the viewer's
// "coverage updates with the α slider" on held-out views with ground truth).
class CoverageCurve {
 public:
  // Validates (ValidateScores with `where`) and sorts the scores.
  explicit CoverageCurve(std::vector<float> scores, const std::string& where = "scores");
  // Coverage(scores, q): fraction of scores ≤ q (1 for q = +∞, 0 for no scores).
  double At(double q) const;
  // Number of scores.
  size_t size() const { return sorted_.size(); }

 private:
  std::vector<float> sorted_;
};

// Coverage pooled over all rays of all plants and per plant.
struct CoverageReport {
  double pooled = 0.0;              // covered rays / all rays
  std::vector<std::string> plants;  // plant names, in input order
  std::vector<double> per_plant;    // covered fraction per plant
  double mean_per_plant = 0.0;      // mean of per_plant (each plant weighs the same)
  double min_per_plant = 0.0;       // worst plant
  double max_per_plant = 0.0;       // best plant
  int64_t num_rays = 0;             // rays in the pooled figure
};

// Coverage of the test plants' scores at scale q, pooled and per plant.
CoverageReport ComputeCoverage(const std::vector<PlantScores>& test_plants, double q);

// Mean interval width: the mean over rays of the ball's diameter 2·q·sqrt(U + ε)
// (+∞ when q = +∞; 0 for no rays). Paper Table 9 "Mean Int. Width".
double MeanIntervalWidth(std::span<const float> u, double q, double epsilon);

// The confidence levels of the ECE and the reliability diagram: 0.01, 0.02, …, 0.99 (99 levels).
std::vector<double> ConfidenceLevels();

// Maps a miscoverage level α to an interval scale q (e.g. q̂(α) of a ConformalQuantile, or the
// uncalibrated χ₃ radius).
using ScaleForAlpha = std::function<double(double alpha)>;

// Reliability diagram: for each nominal confidence level 1−α, the empirical coverage.
struct ReliabilityCurve {
  std::vector<double> nominal;    // 1−α, ascending
  std::vector<double> empirical;  // coverage of the test scores at scale(α)
  double ece = 0.0;               // mean |nominal − empirical|
};

// Reliability curve and ECE of test scores under `scale`, at ConfidenceLevels():
//   ECE = (1/99) Σ_{c ∈ {0.01,…,0.99}} |c − Coverage(test, scale(1 − c))|.
ReliabilityCurve ComputeReliability(std::span<const float> test_scores, const ScaleForAlpha& scale);

// Sparsification curves for AUSE (Ilg et al. 2018). Rays are removed in order of decreasing
// uncertainty (curve by_uncertainty) or of decreasing error (the oracle); after removing the
// fraction f_i = i/steps (i = 0 … steps−1, rounded down to whole rays) the RMSE of the remaining
// errors, sqrt(mean e²), is recorded. AUSE = (1/steps) Σ_i (by_uncertainty_i − oracle_i), the
// area between the curves over f ∈ [0, 1) by the rectangle rule, in the units of the error
// (colour units for e = ‖ĉ − c‖). AUSE = 0 when the uncertainty orders rays as the error does;
// it is ≥ 0 always (the oracle minimises every point).
struct SparsificationCurve {
  std::vector<double> fraction_removed;  // f_i
  std::vector<double> by_uncertainty;    // RMSE of rays kept, removing most uncertain first
  std::vector<double> oracle;            // RMSE of rays kept, removing largest error first
  double ause = 0.0;                     // area between the curves
};

// Sparsification curves and AUSE of per-ray errors and uncertainties (equal sizes, ≥ 1 ray;
// InvariantError otherwise). Ties in the uncertainty are broken by ray index (stable).
SparsificationCurve ComputeSparsification(std::span<const float> errors,
                                          std::span<const float> uncertainty, int steps = 100);

// Mean Gaussian negative log-likelihood of the true colours under an isotropic 3-D Gaussian
// N(ĉ, σ² I₃) with σ² = U + ε per channel:
//   NLL_j = ‖ĉ_j − c_j‖²/(2σ_j²) + (3/2)·log(2π σ_j²),   NLL = mean_j NLL_j   (nats per ray).
// Takes the per-ray errors e_j = ‖ĉ_j − c_j‖. Equal sizes (InvariantError otherwise).
double GaussianNll(std::span<const float> errors, std::span<const float> u, double epsilon);

}  // namespace plantnerf::conformal
