// Plant-level guarantee by conformal risk control (Angelopoulos, Bates, Fisch, Lei, Schuster,
// "Conformal Risk Control", 2022), beyond the paper.
//
// Rays within one plant are correlated, so the exchangeable unit is the plant, not the ray. For a
// threshold λ on the score, plant i's risk is its miscoverage fraction
//
//   L_i(λ) = #{rays j of plant i : s_j > λ} / n_i ∈ [0, 1],
//
// non-increasing in λ and bounded by B = 1. With n_p calibration plants and
// R̂(λ) = (1/n_p) Σ_i L_i(λ) (every plant weighs the same, whatever its ray count), CRC takes
//
//   λ̂(α) = inf { λ : n_p/(n_p+1) · R̂(λ) + 1/(n_p+1) ≤ α },
//
// and guarantees E[L_test(λ̂)] ≤ α for a new exchangeable plant: the expected fraction of a new
// plant's rays outside the interval q = λ̂ is at most α. This needs α ≥ 1/(n_p+1) — with 3
// calibration plants only α ≥ 0.25 is attainable; below that λ̂ = +∞ (say so, never crash).
#pragma once

#include <cstdint>
#include <vector>

#include "core/conformal/scores.h"

namespace plantnerf::conformal {

// The CRC threshold as a function of α, precomputed so that each α is an O(log n) lookup.
class PlantRiskControl {
 public:
  // No plants: λ̂ = +∞ for every α.
  PlantRiskControl() = default;
  // Builds the risk curve R̂ from per-plant scores (validated; plants with no scores are a
  // UserError naming the plant). O(n log n).
  explicit PlantRiskControl(const std::vector<PlantScores>& plants);

  // Number of calibration plants n_p.
  int num_plants() const { return num_plants_; }
  // λ̂(α) of the file comment; +∞ when α < 1/(n_p+1) (infeasible). UserError unless 0 < α < 1.
  double Threshold(double alpha) const;
  // True when λ̂(α) is finite.
  bool IsFeasible(double alpha) const;
  // The smallest α for which a finite threshold exists: 1/(n_p+1).
  double SmallestFeasibleAlpha() const { return 1.0 / (num_plants_ + 1.0); }
  // R̂(λ): the mean over calibration plants of the miss fraction at threshold λ.
  double EmpiricalRisk(double lambda) const;

 private:
  int num_plants_ = 0;
  std::vector<float> values_;  // distinct scores, ascending
  std::vector<double> risk_;   // R̂(values_[i]), non-increasing, last is 0
};

// Miss fraction of one set of scores at threshold q: #{s > q} / n (0 for no scores).
double MissFraction(const std::vector<float>& scores, double q);

}  // namespace plantnerf::conformal
