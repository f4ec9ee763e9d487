// Strata of calibration: Mondrian (class-conditional) split conformal with the plant rays and the
// background rays of the held-out views as two strata, each with its own q̂.
//
// A ray's stratum comes from its plant flag (residual file version 3: the view's plant mask), or,
// for residual files without flags, from its synth region label (label > 0: the ray's first
// ground-truth hit is the plant; exact for synth plants). For exchangeable scores within a
// stratum s of n_s calibration scores, the coverage of a test ray of s is in
// [1 − α, 1 − α + 1/(n_s + 1)] in expectation (for tie-free scores), whatever the other strata do;
// pooled calibration only guarantees the average over strata, weighted by their shares of rays.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/conformal/metrics.h"
#include "core/conformal/quantile.h"
#include "core/conformal/residual_file.h"
#include "core/conformal/scores.h"
#include "core/util/json.h"

namespace plantnerf::conformal {

// Which rays calibrate.
enum class CalibrationStratum {
  kAll = 0,         // every ray, pooled (the only choice without plant flags)
  kPlant = 1,       // rays whose plant flag is 1
  kBackground = 2,  // rays whose plant flag is 0
};

// "all", "plant" or "background".
std::string_view StratumName(CalibrationStratum stratum);
// Parses a name written by StratumName; throws UserError(where, ...) otherwise.
CalibrationStratum ParseStratum(std::string_view name, const std::string& where);

// A plant's residuals with the plant flag of each ray (empty: unknown, no mask).
struct StratifiedResiduals {
  PlantResiduals residuals;   // errors, U_al, U_ep
  std::vector<uint8_t> plant; // 1 plant ray, 0 background ray, one per ray; empty without masks
  // True when every ray has a flag.
  bool HasStrata() const { return !plant.empty() && plant.size() == residuals.size(); }
};

// The plant flags of a residual file: its own (version 3), else region label > 0 (synth region
// labels), else empty.
std::vector<uint8_t> PlantFlagsOf(const ResidualFileData& data);

// The residuals and plant flags of a residual file read with ReadResidualFileData.
StratifiedResiduals ToStratified(ResidualFileData data);

// The rays of `r` in `stratum` (every ray for kAll). InvariantError when `stratum` is not kAll
// and `r` has no plant flags.
PlantResiduals SelectStratum(const StratifiedResiduals& r, CalibrationStratum stratum);

// Coverage of one stratum's test rays under that stratum's own q̂.
struct StratumCoverage {
  std::string stratum;                   // "plant", "background" or "all"
  int64_t calibration_rays = 0;          // n_s, the calibration scores of the stratum
  int64_t test_rays = 0;                 // test rays of the stratum
  std::vector<double> alphas;            // miscoverage levels
  std::vector<double> q_hat;             // q̂_s(α) (may be +∞)
  std::vector<CoverageReport> coverage;  // per α: pooled over the test rays and per test plant
  std::vector<double> mean_width;        // per α: mean interval diameter over the test rays
  // As JSON (infinite values as "inf").
  Json ToJson() const;
};

// Evaluates the stratum `name` with its quantile `q` on `test` (the stratum's rays of each test
// plant, already selected; plants with no ray of the stratum are left out of the per-plant
// figures). Scores use `source` and ε. UserError for an invalid α or ε.
StratumCoverage EvaluateStratum(const std::string& name, const ConformalQuantile& q,
                                const std::vector<PlantResiduals>& test,
                                const std::vector<double>& alphas, double epsilon,
                                UncertaintySource source);

// Mondrian split conformal over the plant and background strata: for each, q̂ from the
// calibration plants' rays of that stratum, coverage on the test plants' rays of it. Every plant
// must have plant flags (UserError naming the first that has none).
std::vector<StratumCoverage> EvaluatePlantBackgroundStrata(
    const std::vector<StratifiedResiduals>& calibration,
    const std::vector<StratifiedResiduals>& test, const std::vector<double>& alphas,
    double epsilon, UncertaintySource source = UncertaintySource::kTotal);

// Today's pooled calibration seen per stratum: one q̂ from every calibration ray, coverage on the
// test plants' plant rays and background rays separately (strata "plant_pooled_q" and
// "background_pooled_q"). Every plant must have plant flags (UserError as above).
std::vector<StratumCoverage> EvaluatePooledOnStrata(
    const std::vector<StratifiedResiduals>& calibration,
    const std::vector<StratifiedResiduals>& test, const std::vector<double>& alphas,
    double epsilon, UncertaintySource source = UncertaintySource::kTotal);

// True when every plant of `plants` has plant flags.
bool AllHaveStrata(const std::vector<StratifiedResiduals>& plants);

// The residuals alone, in order.
std::vector<PlantResiduals> ResidualsOf(const std::vector<StratifiedResiduals>& plants);

// The rays of `stratum` of every plant (SelectStratum).
std::vector<PlantResiduals> SelectStratumOfPlants(const std::vector<StratifiedResiduals>& plants,
                                                  CalibrationStratum stratum);

// The strata evaluations as a JSON array.
Json StrataToJson(const std::vector<StratumCoverage>& strata);

}  // namespace plantnerf::conformal
