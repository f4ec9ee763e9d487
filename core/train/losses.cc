#include "core/train/losses.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/util/check.h"

namespace plantnerf::train {

std::string_view LossKindName(LossKind kind) {
  switch (kind) {
    case LossKind::kNll: return "nll";
    case LossKind::kBetaNll: return "beta_nll";
    case LossKind::kMse: return "mse";
  }
  return "unknown";
}

std::optional<LossKind> LossKindFromName(std::string_view name) {
  for (LossKind kind : {LossKind::kNll, LossKind::kBetaNll, LossKind::kMse}) {
    if (LossKindName(kind) == name) return kind;
  }
  return std::nullopt;
}

bool LossOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (!(beta_nll_exponent >= 0.0 && beta_nll_exponent <= 1.0)) {
    return fail("beta_nll_exponent must lie in [0, 1]");
  }
  if (!(min_beta > 0.0) || !std::isfinite(min_beta)) return fail("min_beta must be > 0");
  return true;
}

template <typename Scalar>
LossResult<Scalar> EvaluateLoss(const LossOptions& options, std::span<const Scalar> pred,
                                std::span<const Scalar> target, std::span<const Scalar> beta,
                                std::span<Scalar> d_pred, std::span<Scalar> d_beta) {
  const size_t n = beta.size();
  THROW_CHECK_EQ(pred.size(), 3 * n);
  THROW_CHECK_EQ(target.size(), 3 * n);
  const bool want_grad = !d_pred.empty();
  if (want_grad) {
    THROW_CHECK_EQ(d_pred.size(), 3 * n);
    THROW_CHECK_EQ(d_beta.size(), n);
  }
  LossResult<Scalar> result;
  if (n == 0) return result;
  const Scalar inv_n = Scalar(1) / static_cast<Scalar>(n);
  const Scalar min_beta = static_cast<Scalar>(options.min_beta);
  const Scalar gamma = static_cast<Scalar>(options.beta_nll_exponent);
  // Accumulate in double whatever Scalar is, so a float batch sum does not lose digits.
  double value_sum = 0.0, sq_sum = 0.0;
  for (size_t r = 0; r < n; ++r) {
    Scalar diff[3];
    Scalar sq = 0;
    for (int k = 0; k < 3; ++k) {
      diff[k] = pred[3 * r + k] - target[3 * r + k];
      sq += diff[k] * diff[k];
    }
    sq_sum += static_cast<double>(sq);
    if (options.kind == LossKind::kMse) {
      value_sum += static_cast<double>(sq) / 3.0;
      if (want_grad) {
        for (int k = 0; k < 3; ++k) d_pred[3 * r + k] = Scalar(2) * diff[k] * inv_n / Scalar(3);
        d_beta[r] = 0;
      }
      continue;
    }
    const bool clamped = !(beta[r] > min_beta);
    const Scalar b = clamped ? min_beta : beta[r];
    // β is the variance of EACH colour channel (isotropic 3-D Gaussian N(ĉ, β I₃)): the log
    // term is (3/2) log β, so the optimum for a fixed residual is β = ‖ĉ−c‖²/3.
    const Scalar nll = sq / (Scalar(2) * b) + Scalar(1.5) * std::log(b);
    // β-NLL: weight w = β^γ, treated as a constant (stop-gradient) in the backward pass.
    const Scalar weight =
        options.kind == LossKind::kBetaNll && gamma != Scalar(0) ? std::pow(b, gamma) : Scalar(1);
    value_sum += static_cast<double>(weight * nll);
    if (want_grad) {
      const Scalar s = weight * inv_n;
      for (int k = 0; k < 3; ++k) d_pred[3 * r + k] = s * diff[k] / b;
      d_beta[r] = clamped ? Scalar(0) : s * (Scalar(1.5) / b - sq / (Scalar(2) * b * b));
    }
  }
  result.value = static_cast<Scalar>(value_sum / static_cast<double>(n));
  result.mse = static_cast<Scalar>(sq_sum / (3.0 * static_cast<double>(n)));
  return result;
}

template LossResult<float> EvaluateLoss<float>(const LossOptions&, std::span<const float>,
                                               std::span<const float>, std::span<const float>,
                                               std::span<float>, std::span<float>);
template LossResult<double> EvaluateLoss<double>(const LossOptions&, std::span<const double>,
                                                 std::span<const double>,
                                                 std::span<const double>, std::span<double>,
                                                 std::span<double>);

}  // namespace plantnerf::train
