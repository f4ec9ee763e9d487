// Non-conformity scores of split-conformal calibration (paper Eq. 6):
//
//   s_j = ‖ĉ_j − c_j‖ / sqrt(U_j + ε),
//
// where ĉ_j is the predicted colour of ray j, c_j its true colour, U_j an uncertainty (variance)
// of the ray — U_total = U_al + U_ep for the method itself, or U_al / U_ep alone for the
// baselines — and ε > 0 a stabiliser (default 1e-6). Because ε > 0, U = 0 never divides by zero.
// The interval ‖c − ĉ‖ ≤ q·sqrt(U + ε) holds exactly when s ≤ q, so every coverage figure in
// this module is computed on scores.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace plantnerf::conformal {

// Default ε of Eq. 6.
inline constexpr double kDefaultEpsilon = 1e-6;

// Which uncertainty a score (and its interval) is normalised by.
enum class UncertaintySource {
  kTotal = 0,      // U_total = U_al + U_ep (the method)
  kAleatoric = 1,  // U_al alone (baseline)
  kEpistemic = 2,  // U_ep alone (baseline)
};

// "total", "aleatoric" or "epistemic".
std::string_view UncertaintySourceName(UncertaintySource source);
// Parses a name written by UncertaintySourceName; throws UserError(where, ...) otherwise.
UncertaintySource ParseUncertaintySource(std::string_view name, const std::string& where);

// Throws UserError(where, ...) unless ε is finite and in (0, 1].
void ValidateEpsilon(double epsilon, const std::string& where);

// Per-ray colour errors e_j = ‖ĉ_j − c_j‖ (Euclidean over the 3 channels). `pred_rgb` and
// `true_rgb` are interleaved RGB (3 floats per ray) of equal size. Throws UserError(where, ...)
// naming the first non-finite value or a size mismatch.
std::vector<float> ColorErrors(std::span<const float> pred_rgb, std::span<const float> true_rgb,
                               const std::string& where);

// Scores s_j = errors_j / sqrt(u_j + ε) from precomputed errors (one per ray) and
// uncertainties (one per ray). Throws UserError(where, ...) on a size mismatch, a negative or
// non-finite error or uncertainty, or an invalid ε.
std::vector<float> ScoresFromErrors(std::span<const float> errors, std::span<const float> u,
                                    double epsilon, const std::string& where);

// Scores from arrays (paper Eq. 6): interleaved predicted and true RGB (3 floats per ray) and
// one uncertainty per ray. Same errors as ScoresFromErrors.
std::vector<float> ComputeScores(std::span<const float> pred_rgb, std::span<const float> true_rgb,
                                 std::span<const float> u, double epsilon,
                                 const std::string& where);

// The scores of one plant: the exchangeable unit of calibration (rays within a plant are
// correlated; plants are drawn independently).
struct PlantScores {
  std::string plant;          // plant name (project folder name)
  std::vector<float> scores;  // one score per ray, any order
};

// Per-ray quantities of one plant, enough for every method and metric of this module:
// colour error and the two uncertainty components (variances, per colour channel).
struct PlantResiduals {
  std::string plant;         // plant name
  std::vector<float> error;  // ‖ĉ − c‖ per ray
  std::vector<float> u_al;   // aleatoric variance per ray (composited β)
  std::vector<float> u_ep;   // epistemic variance per ray (MC-Dropout)

  // Number of rays.
  size_t size() const { return error.size(); }
  // The uncertainty of `source` per ray (U_al + U_ep for kTotal).
  std::vector<float> Uncertainty(UncertaintySource source) const;
  // Scores of this plant for `source` (Eq. 6). `where` names the data in errors.
  PlantScores Scores(UncertaintySource source, double epsilon, const std::string& where) const;
  // Throws UserError(where, ...) unless the three arrays have one entry per ray, all finite
  // and non-negative.
  void Validate(const std::string& where) const;
};

// Builds PlantResiduals from interleaved RGB arrays and per-ray U_al, U_ep (validated).
PlantResiduals MakePlantResiduals(std::string plant, std::span<const float> pred_rgb,
                                  std::span<const float> true_rgb, std::span<const float> u_al,
                                  std::span<const float> u_ep, const std::string& where);

// Scores of every plant for `source`.
std::vector<PlantScores> ScoresOfPlants(const std::vector<PlantResiduals>& plants,
                                        UncertaintySource source, double epsilon);

// All scores of all plants in one array (plant order, then ray order).
std::vector<float> PooledScores(const std::vector<PlantScores>& plants);

}  // namespace plantnerf::conformal
