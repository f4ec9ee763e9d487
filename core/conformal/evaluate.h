// The comparison table of calibration methods (paper Tables 5, 7, 9): every method of
// StandardMethods() calibrated on the calibration plants and evaluated on the test plants —
// coverage (pooled and per plant) and mean width at each α, ECE over 0.01…0.99, AUSE and
// Gaussian NLL. Arrays in, numbers out: the pipeline gathers PlantResiduals from rendered
// held-out views and hands them over.
#pragma once

#include <string>
#include <vector>

#include "core/conformal/baselines.h"
#include "core/conformal/calibration_store.h"
#include "core/conformal/metrics.h"
#include "core/conformal/scores.h"
#include "core/conformal/strata.h"
#include "core/util/json.h"

namespace plantnerf::conformal {

// Options of the coverage evaluation.
struct CoverageOptions {
  std::vector<double> alphas = {0.05, 0.10, 0.15, 0.20};  // miscoverage levels of the table
  double epsilon = kDefaultEpsilon;                       // ε of Eq. 6
  // U_al and U_ep are per-channel variances (the pipeline's convention: β of the per-channel NLL
  // and 1/(3(K−1)) Σ‖ĉ_k − ĉ‖²), so by default the Gaussian quantities — the uncalibrated χ₃
  // intervals and the NLL — use σ² = U as given. True for residual files written before that
  // convention, whose U_al (β of the NLL with ½ log β) and U_ep are both sums over RGB (traces):
  // the Gaussian quantities then use σ² = U/3. Conformal scores use U exactly as stored either
  // way (a common factor cancels in calibration).
  bool trace_variances = false;

  // True when every α is in (0, 1), there is at least one, and ε is in (0, 1]; otherwise
  // writes why to `error` (if not null).
  bool IsValid(std::string* error) const;
};

// One method at one α.
struct MethodAtAlpha {
  double alpha = 0.0;       // miscoverage level
  double scale = 0.0;       // q (q̂, λ̂ or the χ₃ radius); may be +∞
  CoverageReport coverage;  // on the test plants
  double mean_width = 0.0;  // MeanIntervalWidth over all test rays
};

// One method over all α, with its α-free metrics.
struct MethodEvaluation {
  IntervalMethod method;                // name, uncertainty, calibration
  std::vector<MethodAtAlpha> at_alpha;  // one per CoverageOptions::alphas
  ReliabilityCurve reliability;         // coverage at 0.01…0.99 and the ECE
  double ause = 0.0;                    // AUSE of the method's uncertainty (pooled test rays)
  double nll = 0.0;                     // GaussianNll with U of the method's source
};

// Evaluates `methods` (default: StandardMethods()). UserError when options are invalid, there
// are no calibration or no test plants, or any plant's data is invalid (naming the plant).
std::vector<MethodEvaluation> EvaluateMethods(
    const std::vector<PlantResiduals>& calibration, const std::vector<PlantResiduals>& test,
    const CoverageOptions& options, const std::vector<IntervalMethod>& methods = StandardMethods());

// Evaluates against a saved calibration store (`plantnerf coverage --cal`): "conformal" and
// "conformal_plant" from the store's scores (suffixed "_aleatoric"/"_epistemic" when the store was
// built on that source), plus the three uncalibrated methods. The calibrated U_al / U_ep
// baselines need the calibration plants' residuals (EvaluateMethods). ε is the store's.
std::vector<MethodEvaluation> EvaluateWithStore(const CalibrationStore& store,
                                                const std::vector<PlantResiduals>& test,
                                                const CoverageOptions& options);

// Per stratum of `store` (core/conformal/strata.h): each stratum's q̂ on the test plants' rays of
// that stratum; for a pooled store ("all"), its one q̂ on the plant rays and on the background
// rays separately ("plant_pooled_q", "background_pooled_q"). Empty when a test plant has no plant
// flags. ε and the uncertainty source are the store's.
std::vector<StratumCoverage> EvaluateStrataWithStore(const CalibrationStore& store,
                                                     const std::vector<StratifiedResiduals>& test,
                                                     const CoverageOptions& options);

// The evaluation as JSON (infinite values as "inf"): one object per method with per-α pooled
// and per-plant coverage, widths, ECE, AUSE and NLL.
Json EvaluationToJson(const std::vector<MethodEvaluation>& evaluations);

}  // namespace plantnerf::conformal
