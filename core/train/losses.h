// Photometric losses of the trainer, each with its value and its gradient with respect to the
// composited ray colour ĉ and the composited ray variance β (paper Eq. 5).
//
// Variance convention (the whole pipeline's): β is a PER-CHANNEL variance. The residual ĉ − c of a
// ray is read as N(0, β I₃), so the NLL is ‖ĉ−c‖²/(2β) + (3/2) log β (constants dropped) and its
// optimum for a fixed residual is β = ‖ĉ−c‖²/3, the mean squared error per channel. U_al (the
// composited β) and U_ep (core/uncertainty) are both per-channel variances, so U_total = U_al + U_ep
// is one too, and the χ₃ interval of radius χ₃⁻¹(1−α)·sqrt(U_total) has nominal coverage 1−α.
//
// All losses are means over the rays of a batch. The gradients are of that mean, so they already
// carry the 1/|B| factor. They are templated on the scalar type so the tests can check them by
// finite differences in double; the trainer uses float.
#pragma once

#include <Eigen/Core>

#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace plantnerf::train {

// Which photometric loss drives training.
enum class LossKind {
  kNll,      // heteroscedastic Gaussian NLL (paper Eq. 5, β per channel): ‖ĉ−c‖²/(2β) + (3/2) log β
  kBetaNll,  // β-NLL (Seitzer et al. 2022): the NLL of each ray weighted by stop-grad(β^γ)
  kMse,      // ‖ĉ−c‖² averaged over rays and channels; β gets no gradient
};

// "nll", "beta_nll", "mse".
std::string_view LossKindName(LossKind kind);
// Inverse of LossKindName; nullopt for any other string.
std::optional<LossKind> LossKindFromName(std::string_view name);

// Options of the photometric loss.
struct LossOptions {
  LossKind kind = LossKind::kNll;  // which loss (default: the paper's NLL)
  double beta_nll_exponent = 0.5;  // γ of β-NLL: weight = stop-grad(β_ray^γ); 0 gives plain NLL
  double min_beta = 1e-4;          // β_ray is clamped to ≥ this before use (gradient 0 below it)

  // Checks the exponent lies in [0, 1] and min_beta > 0 and finite.
  bool IsValid(std::string* error) const;
};

// The loss over a batch and its gradients. Inputs per ray r: predicted colour ĉ_r (3), target
// c_r (3), composited variance β_r (> 0). Outputs d_pred (3 per ray) and d_beta (1 per ray) are
// overwritten with ∂L/∂ĉ_r and ∂L/∂β_r.
template <typename Scalar>
struct LossResult {
  Scalar value = 0;  // the batch loss
  Scalar mse = 0;    // mean over rays and channels of (ĉ−c)², for PSNR, whatever the loss
};

// Evaluates the loss `options.kind` over `num_rays` rays. `pred`, `target`, `d_pred` hold
// 3·num_rays values (rgb per ray, contiguous); `beta`, `d_beta` hold num_rays values. d_pred and
// d_beta may be empty spans when the gradient is not wanted. num_rays = 0 gives value 0.
template <typename Scalar>
LossResult<Scalar> EvaluateLoss(const LossOptions& options, std::span<const Scalar> pred,
                                std::span<const Scalar> target, std::span<const Scalar> beta,
                                std::span<Scalar> d_pred, std::span<Scalar> d_beta);

}  // namespace plantnerf::train
