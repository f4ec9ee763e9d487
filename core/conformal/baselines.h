// Baselines of the comparison table (paper Tables 5 and 7).
//
// Uncalibrated MC-Dropout: treat the residual ĉ − c as an isotropic 3-D Gaussian with variance
// σ² = U per colour channel. Then ‖ĉ − c‖/σ follows the chi distribution with 3 degrees of
// freedom, and the ball of radius r = χ₃⁻¹(1−α)·σ (χ₃⁻¹ = sqrt of the χ²₃ quantile) has nominal
// coverage 1−α. We use σ = sqrt(U + ε) so that the interval has exactly the form of the
// conformal one (ε = 1e-6 changes nothing measurable), i.e. the uncalibrated method is the
// conformal interval with q = UncalibratedScale(α) instead of q̂(α).
//
// (A per-channel alternative, |ĉ_c − c_c| ≤ z_{1−α/2}·σ per channel, is a box rather than a ball;
// we do not use it, so every method here is a ball and widths compare directly.)
//
// Aleatoric-only and epistemic-only: the same intervals (calibrated with their own q̂, or
// uncalibrated with the χ₃ radius) with U = U_al or U = U_ep instead of U_total.
#pragma once

#include <string>
#include <vector>

#include "core/conformal/scores.h"

namespace plantnerf::conformal {

// CDF of the chi distribution with 3 degrees of freedom (the norm of a standard normal 3-vector):
// F(r) = erf(r/√2) − sqrt(2/π)·r·exp(−r²/2), 0 for r ≤ 0.
double Chi3Cdf(double r);

// Inverse of Chi3Cdf for p ∈ [0, 1) (bisection to 1e-14 relative; +∞ for p = 1). UserError for
// p outside [0, 1].
double Chi3Quantile(double p);

// The uncalibrated radius scale at level α: Chi3Quantile(1 − α) (e.g. 2.5003 for α = 0.1).
double UncalibratedScale(double alpha);

// How an interval's scale q is chosen.
enum class Calibration {
  kNone = 0,       // uncalibrated: q = UncalibratedScale(α) (Gaussian χ₃ radius)
  kConformal = 1,  // split conformal over pooled rays: q = q̂(α) (paper Eq. 7)
  kPlantRisk = 2,  // plant-level conformal risk control: q = λ̂(α) (risk_control.h)
};

// One row of the comparison: which uncertainty, and how q is chosen.
struct IntervalMethod {
  std::string name;                                      // e.g. "conformal", "mc_dropout"
  UncertaintySource source = UncertaintySource::kTotal;  // U in the radius
  Calibration calibration = Calibration::kConformal;     // how q is chosen
};

// The seven methods of the table: "conformal", "conformal_plant" (CRC), "mc_dropout"
// (uncalibrated, U_total), "conformal_aleatoric", "uncalibrated_aleatoric",
// "conformal_epistemic", "uncalibrated_epistemic".
std::vector<IntervalMethod> StandardMethods();

}  // namespace plantnerf::conformal
