#include "core/eval/statistics.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>

#include "core/util/check.h"
#include "core/util/rng.h"

namespace plantnerf::eval {

namespace {

// Linear-interpolation percentile of sorted values, p ∈ [0, 1].
double Percentile(const std::vector<double>& sorted, double p) {
  const double pos = p * (sorted.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(sorted.size() - 1, lo + 1);
  return sorted[lo] + (pos - lo) * (sorted[hi] - sorted[lo]);
}

}  // namespace

bool BootstrapOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (resamples < 100) return fail(fmt::format("resamples must be >= 100, got {}", resamples));
  if (!(confidence > 0.0 && confidence < 1.0)) {
    return fail(fmt::format("confidence must be in (0, 1), got {}", confidence));
  }
  return true;
}

BootstrapInterval BootstrapCi(std::span<const double> values,
                              const std::function<double(std::span<const double>)>& statistic,
                              const BootstrapOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("bootstrap options", error);
  if (values.empty()) throw UserError("bootstrap", "no values", "0", ">= 1 value");
  BootstrapInterval ci;
  ci.n = static_cast<int>(values.size());
  ci.estimate = statistic(values);
  Rng rng(options.seed);
  std::vector<double> sample(values.size());
  std::vector<double> stats(options.resamples);
  for (int b = 0; b < options.resamples; ++b) {
    for (double& v : sample) v = values[rng.UniformInt(static_cast<uint32_t>(values.size()))];
    stats[b] = statistic(sample);
  }
  std::sort(stats.begin(), stats.end());
  ci.lower = Percentile(stats, 0.5 * (1.0 - options.confidence));
  ci.upper = Percentile(stats, 0.5 * (1.0 + options.confidence));
  return ci;
}

BootstrapInterval BootstrapMeanCi(std::span<const double> values, const BootstrapOptions& options) {
  return BootstrapCi(
      values,
      [](std::span<const double> v) {
        return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
      },
      options);
}

double NormalCdf(double z) { return 0.5 * std::erfc(-z / std::numbers::sqrt2); }

bool WilcoxonOptions::IsValid(std::string* error) const {
  if (exact_max_n < 0 || exact_max_n > 1000) {
    if (error) *error = fmt::format("exact_max_n must be in [0, 1000], got {}", exact_max_n);
    return false;
  }
  return true;
}

WilcoxonResult WilcoxonSignedRank(std::span<const double> x, std::span<const double> y,
                                  const WilcoxonOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("Wilcoxon options", error);
  if (x.size() != y.size()) {
    throw UserError("Wilcoxon signed-rank", "paired samples of different sizes",
                    fmt::format("{} vs {}", x.size(), y.size()), "equal sizes");
  }
  WilcoxonResult r;
  std::vector<double> d;
  for (size_t i = 0; i < x.size(); ++i) {
    const double di = x[i] - y[i];
    if (!std::isfinite(di)) {
      throw UserError("Wilcoxon signed-rank", fmt::format("pair {} is not finite", i),
                      fmt::format("{} - {}", x[i], y[i]), "finite values");
    }
    if (di == 0.0) {
      ++r.num_zeros;
    } else {
      d.push_back(di);
    }
  }
  const int n = static_cast<int>(d.size());
  r.n = n;
  if (n == 0) return r;
  // Midranks of |d|, doubled so that they are integers (2·rank ∈ ℕ).
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return std::abs(d[a]) < std::abs(d[b]); });
  std::vector<int> rank2(n);
  double tie_term = 0.0;
  for (int i = 0; i < n;) {
    int j = i;
    while (j + 1 < n && std::abs(d[order[j + 1]]) == std::abs(d[order[i]])) ++j;
    const int t = j - i + 1;
    for (int k = i; k <= j; ++k) rank2[order[k]] = (i + 1) + (j + 1);  // 2 × midrank
    tie_term += (static_cast<double>(t) * t * t - t) / 48.0;
    i = j + 1;
  }
  int w_plus2 = 0;
  for (int i = 0; i < n; ++i) {
    if (d[i] > 0) w_plus2 += rank2[i];
  }
  const double total = n * (n + 1) / 2.0;
  r.w_plus = w_plus2 / 2.0;
  r.w_minus = total - r.w_plus;
  r.statistic = std::min(r.w_plus, r.w_minus);
  const double mean = total / 2.0;
  const double var = n * (n + 1.0) * (2.0 * n + 1.0) / 24.0 - tie_term;
  const double sd = std::sqrt(std::max(var, 0.0));
  r.z = sd > 0.0 ? (r.w_plus - mean) / sd : 0.0;

  double p_less = 1.0, p_greater = 1.0;  // P(W+ ≤ w+), P(W+ ≥ w+) under H0
  if (n <= options.exact_max_n) {
    r.exact = true;
    const int max_sum = n * (n + 1);  // Σ rank2
    // count[s] = number of sign assignments with Σ_{positive} rank2 = s (as a probability).
    std::vector<double> prob(max_sum + 1, 0.0);
    prob[0] = 1.0;
    int reach = 0;
    for (int i = 0; i < n; ++i) {
      for (int s = reach; s >= 0; --s) {
        if (prob[s] != 0.0) prob[s + rank2[i]] += prob[s];
      }
      reach += rank2[i];
      for (int s = 0; s <= reach; ++s) prob[s] *= 0.5;
    }
    p_less = 0.0;
    p_greater = 0.0;
    for (int s = 0; s <= max_sum; ++s) {
      if (s <= w_plus2) p_less += prob[s];
      if (s >= w_plus2) p_greater += prob[s];
    }
  } else {
    // Continuity correction of 0.5 towards the mean.
    if (sd > 0.0) {
      p_less = NormalCdf((r.w_plus - mean + 0.5) / sd);
      p_greater = 1.0 - NormalCdf((r.w_plus - mean - 0.5) / sd);
    }
  }
  p_less = std::min(1.0, p_less);
  p_greater = std::min(1.0, p_greater);
  switch (options.alternative) {
    case Alternative::kGreater:
      r.p_value = p_greater;
      break;
    case Alternative::kLess:
      r.p_value = p_less;
      break;
    case Alternative::kTwoSided:
      r.p_value = std::min(1.0, 2.0 * std::min(p_less, p_greater));
      break;
  }
  return r;
}

AdjustedPValues HolmAdjust(std::span<const double> p_values) {
  AdjustedPValues out;
  out.raw.assign(p_values.begin(), p_values.end());
  const size_t m = out.raw.size();
  for (size_t i = 0; i < m; ++i) {
    const double p = out.raw[i];
    if (!(p >= 0.0 && p <= 1.0)) {
      throw UserError("Holm correction", fmt::format("p-value {} is invalid", i),
                      fmt::format("{}", p), "a p-value in [0, 1]");
    }
  }
  std::vector<size_t> order(m);
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return out.raw[a] < out.raw[b]; });
  out.adjusted.assign(m, 0.0);
  double running = 0.0;  // the step-down maximum keeps the adjusted values monotone
  for (size_t r = 0; r < m; ++r) {
    const double scaled = std::min(1.0, static_cast<double>(m - r) * out.raw[order[r]]);
    running = std::max(running, scaled);
    out.adjusted[order[r]] = running;
  }
  return out;
}

}  // namespace plantnerf::eval
