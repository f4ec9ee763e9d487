#include "core/conformal/baselines.h"

#include <cmath>
#include <limits>
#include <numbers>

#include "core/conformal/quantile.h"
#include "core/util/check.h"

namespace plantnerf::conformal {

double Chi3Cdf(double r) {
  if (!(r > 0.0)) return 0.0;
  if (std::isinf(r)) return 1.0;
  return std::erf(r / std::numbers::sqrt2) -
         std::sqrt(2.0 / std::numbers::pi) * r * std::exp(-0.5 * r * r);
}

double Chi3Quantile(double p) {
  if (!(p >= 0.0 && p <= 1.0)) {
    throw UserError("probability", "out of range", fmt::format("{}", p), "a number in [0, 1]");
  }
  if (p == 0.0) return 0.0;
  if (p == 1.0) return std::numeric_limits<double>::infinity();
  double lo = 0.0;
  double hi = 1.0;
  while (Chi3Cdf(hi) < p) hi *= 2.0;  // terminates: Chi3Cdf(hi) → 1 and p < 1
  for (int i = 0; i < 200 && hi - lo > 1e-14 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (Chi3Cdf(mid) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double UncalibratedScale(double alpha) {
  ValidateAlpha(alpha, "alpha");
  return Chi3Quantile(1.0 - alpha);
}

std::vector<IntervalMethod> StandardMethods() {
  return {
      {"conformal", UncertaintySource::kTotal, Calibration::kConformal},
      {"conformal_plant", UncertaintySource::kTotal, Calibration::kPlantRisk},
      {"mc_dropout", UncertaintySource::kTotal, Calibration::kNone},
      {"conformal_aleatoric", UncertaintySource::kAleatoric, Calibration::kConformal},
      {"uncalibrated_aleatoric", UncertaintySource::kAleatoric, Calibration::kNone},
      {"conformal_epistemic", UncertaintySource::kEpistemic, Calibration::kConformal},
      {"uncalibrated_epistemic", UncertaintySource::kEpistemic, Calibration::kNone},
  };
}

}  // namespace plantnerf::conformal
