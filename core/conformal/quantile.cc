#include "core/conformal/quantile.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/util/check.h"

namespace plantnerf::conformal {

void ValidateAlpha(double alpha, const std::string& where) {
  if (!(alpha > 0.0 && alpha < 1.0)) {
    throw UserError(where, "miscoverage level alpha out of range", fmt::format("{}", alpha),
                    "a number strictly between 0 and 1, e.g. 0.1 for 90 % coverage");
  }
}

int64_t ConformalRank(int64_t n, double alpha) {
  THROW_CHECK_GE(n, 0);
  ValidateAlpha(alpha, "alpha");
  const double n1 = static_cast<double>(n + 1);  // exact for n < 2^53
  // k = (n+1) − ⌊(n+1)(α + δ)⌋ equals ⌈(n+1)(1−α)⌉ except for α within δ below a multiple of
  // 1/(n+1), which counts as that multiple (see quantile.h).
  const double m = std::floor(n1 * (alpha + kAlphaTolerance));
  const int64_t k = (n + 1) - static_cast<int64_t>(m);
  return std::clamp<int64_t>(k, 1, n + 1);
}

void ValidateScores(std::span<const float> scores, const std::string& where) {
  for (size_t i = 0; i < scores.size(); ++i) {
    const float s = scores[i];
    if (std::isnan(s) || std::isinf(s) || s < 0.0f) {
      throw UserError(where, fmt::format("non-conformity score {} is invalid", i),
                      fmt::format("{}", s), "a finite score >= 0 (a norm divided by a root)");
    }
  }
}

ConformalQuantile::ConformalQuantile(std::vector<float> scores, const std::string& where) {
  ValidateScores(scores, where);
  std::sort(scores.begin(), scores.end());
  sorted_ = std::move(scores);
}

ConformalQuantile ConformalQuantile::FromSorted(std::vector<float> sorted_scores,
                                                const std::string& where) {
  ValidateScores(sorted_scores, where);
  for (size_t i = 1; i < sorted_scores.size(); ++i) {
    if (sorted_scores[i] < sorted_scores[i - 1]) {
      throw UserError(where, fmt::format("scores are not sorted at index {}", i),
                      fmt::format("{} after {}", sorted_scores[i], sorted_scores[i - 1]),
                      "ascending scores");
    }
  }
  ConformalQuantile q;
  q.sorted_ = std::move(sorted_scores);
  return q;
}

double ConformalQuantile::Quantile(double alpha) const {
  const int64_t k = Rank(alpha);
  if (k > n()) return std::numeric_limits<double>::infinity();
  return static_cast<double>(sorted_[static_cast<size_t>(k - 1)]);
}

double ConformalQuantile::ExpectedCoverage(double alpha) const {
  const int64_t k = Rank(alpha);
  if (k > n()) return 1.0;
  return static_cast<double>(k) / static_cast<double>(n() + 1);
}

}  // namespace plantnerf::conformal
