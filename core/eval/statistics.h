// Statistics for comparing methods over plants (paper §4.3): percentile-bootstrap confidence
// intervals and the Wilcoxon signed-rank test. Definitions repeated in docs/metrics.md.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

namespace plantnerf::eval {

// Bootstrap options.
struct BootstrapOptions {
  int resamples = 10000;          // B, number of resamples with replacement
  double confidence = 0.95;       // central interval probability
  uint64_t seed = 0x5eed5eedULL;  // Rng seed: the interval is deterministic for a seed

  // True when B ≥ 100 and 0 < confidence < 1; otherwise writes why to `error` (if not null).
  bool IsValid(std::string* error) const;
};

// A statistic with its bootstrap interval.
struct BootstrapInterval {
  double estimate = 0.0;  // the statistic on the original sample
  double lower = 0.0;     // (1−confidence)/2 percentile of the bootstrap distribution
  double upper = 0.0;     // (1+confidence)/2 percentile
  int n = 0;              // sample size (plants)
};

// Percentile bootstrap of `statistic` over `values` (one value per plant). Percentiles use linear
// interpolation between order statistics of the B bootstrap values. A single value gives a
// zero-width interval; no values are a UserError.
BootstrapInterval BootstrapCi(std::span<const double> values,
                              const std::function<double(std::span<const double>)>& statistic,
                              const BootstrapOptions& options = {});

// BootstrapCi of the mean.
BootstrapInterval BootstrapMeanCi(std::span<const double> values,
                                  const BootstrapOptions& options = {});

// Standard normal CDF Φ(z).
double NormalCdf(double z);

// Which alternative hypothesis the p-value is for.
enum class Alternative {
  kTwoSided = 0,  // median difference ≠ 0
  kGreater = 1,   // x − y tends to be > 0
  kLess = 2,      // x − y tends to be < 0
};

// Wilcoxon signed-rank options.
struct WilcoxonOptions {
  Alternative alternative = Alternative::kTwoSided;  // H1
  int exact_max_n = 50;  // exact null distribution when n (non-zero differences) ≤ this

  // True when exact_max_n is in [0, 1000]; otherwise writes why to `error` (if not null).
  bool IsValid(std::string* error) const;
};

// The result of a Wilcoxon signed-rank test.
struct WilcoxonResult {
  int n = 0;               // non-zero differences used (zeros are dropped, Wilcoxon's method)
  int num_zeros = 0;       // differences equal to zero (dropped)
  double w_plus = 0.0;     // sum of the (mid)ranks of |d| over positive differences
  double w_minus = 0.0;    // the same over negative differences; w_plus + w_minus = n(n+1)/2
  double statistic = 0.0;  // T = min(w_plus, w_minus)
  double z = 0.0;          // normal-approximation z (also reported when exact)
  double p_value = 1.0;    // for the chosen alternative
  bool exact = false;      // true: exact permutation distribution; false: normal approximation
};

// Wilcoxon signed-rank test of paired samples (d_i = x_i − y_i). Ties in |d| get midranks.
// Exact: the null distribution of W+ given the (mid)ranks is enumerated by dynamic programming
// over the 2^n equally likely sign assignments (conditional on ties, so exact with ties too).
// Normal approximation (n > exact_max_n): E[W+] = n(n+1)/4,
// Var[W+] = n(n+1)(2n+1)/24 − Σ_t (t³ − t)/48 over tie groups of size t, continuity correction
// 0.5 towards the mean. Two-sided p = min(1, 2·one-sided). No non-zero differences: p = 1.
// x and y of different sizes are a UserError.
WilcoxonResult WilcoxonSignedRank(std::span<const double> x, std::span<const double> y,
                                  const WilcoxonOptions& options = {});

// Raw and multiplicity-adjusted p-values of a family of tests.
struct AdjustedPValues {
  std::vector<double> raw;       // the p-values as given, in input order
  std::vector<double> adjusted;  // Holm-adjusted, same order; adjusted[i] >= raw[i]
};

// Holm's step-down correction (controls the family-wise error rate at any level under any
// dependence): with the m p-values sorted ascending p₍₁₎ ≤ … ≤ p₍ₘ₎,
// adjusted₍ᵢ₎ = max_{j ≤ i} min(1, (m − j + 1)·p₍ⱼ₎), returned in input order (ties keep input
// order). Reject hypothesis i at level a when adjusted[i] ≤ a. An empty family gives empty
// vectors; a p-value outside [0, 1] or NaN is a UserError.
AdjustedPValues HolmAdjust(std::span<const double> p_values);

}  // namespace plantnerf::eval
