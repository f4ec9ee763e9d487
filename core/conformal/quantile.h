// The split-conformal quantile (paper Eq. 7) with O(1) lookup for any α.
//
// For n calibration scores and a miscoverage level α ∈ (0, 1):
//
//   k = ⌈(n+1)(1−α)⌉,   q̂(α) = the k-th smallest score,   q̂ = +∞ when k > n.
//
// Then for a test score exchangeable with the calibration scores, P(s ≤ q̂) ≥ 1−α, and for
// continuous (tie-free) scores P(s ≤ q̂) = k/(n+1) ≤ 1−α + 1/(n+1).
//
// Floating point. k is computed as (n+1) − ⌊(n+1)·(α + δ)⌋ with δ = 1e-12 (kAlphaTolerance).
// This is the same integer as ⌈(n+1)(1−α)⌉ except that an α within δ BELOW an exact multiple
// j/(n+1) counts as that multiple (k = n+1−j instead of n+2−j): α = 1 − 0.9 = 0.09999999999999998
// with n = 9 gives k = 9, as α = 0.1 does, not 10. An α at or above a multiple needs no tolerance
// (⌊(n+1)α⌋ is already j). The price: for such α, P(s ≤ q̂) = 1 − j/(n+1) ≥ 1 − α − δ, a coverage
// change of at most δ, far below anything measurable.
//
// Edge cases. α → 0: k = n+1 > n, so q̂ = +∞ (α = 1e-9 gives +∞ whenever n+1 < 1e9). α → 1:
// k is clamped to at least 1, so q̂ is the smallest score (for α within δ below 1 the tolerance
// alone would give k = 0, an empty interval; the clamp restores the exact rule's k = 1).
// n = 0 (no scores): q̂ = +∞ for every α. α outside (0, 1) or NaN is a UserError.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace plantnerf::conformal {

// δ of the rank computation above.
inline constexpr double kAlphaTolerance = 1e-12;

// Throws UserError(where, ...) unless 0 < α < 1.
void ValidateAlpha(double alpha, const std::string& where);

// The conformal rank k ∈ [1, n+1] for n scores at level α (see the file comment); k = n+1
// means q̂ = +∞. Throws UserError("alpha", ...) for α outside (0, 1); InvariantError if n < 0.
int64_t ConformalRank(int64_t n, double alpha);

// Throws UserError(where, ...) naming the first NaN, infinite or negative score.
void ValidateScores(std::span<const float> scores, const std::string& where);

// q̂(α) over a set of calibration scores, kept sorted so that any α is an O(1) lookup.
class ConformalQuantile {
 public:
  // No scores: q̂ = +∞ for every α.
  ConformalQuantile() = default;
  // Takes any-order scores, validates them (ValidateScores with `where`) and sorts them.
  explicit ConformalQuantile(std::vector<float> scores, const std::string& where = "scores");
  // Takes scores that are already sorted ascending (as in a calibration store); validates them
  // and that they are sorted, O(n). Throws UserError(where, ...) otherwise.
  static ConformalQuantile FromSorted(std::vector<float> sorted_scores, const std::string& where);

  // Number of calibration scores n.
  int64_t n() const { return static_cast<int64_t>(sorted_.size()); }
  // The rank k of the file comment.
  int64_t Rank(double alpha) const { return ConformalRank(n(), alpha); }
  // q̂(α): the Rank(α)-th smallest score, +∞ when Rank(α) > n. O(1).
  double Quantile(double alpha) const;
  // True when q̂(α) is finite, i.e. α ≥ 1/(n+1) (up to the tolerance).
  bool IsFinite(double alpha) const { return Rank(alpha) <= n(); }
  // The smallest α with a finite q̂: 1/(n+1) (1 when n = 0, i.e. never).
  double SmallestAlphaWithFiniteQuantile() const { return 1.0 / static_cast<double>(n() + 1); }
  // The exact expected coverage for continuous exchangeable scores, min(k, n+1)/(n+1)
  // (1 when q̂ = +∞: the interval is everything).
  double ExpectedCoverage(double alpha) const;
  // The sorted scores (ascending).
  std::span<const float> sorted_scores() const { return sorted_; }

 private:
  std::vector<float> sorted_;
};

}  // namespace plantnerf::conformal
