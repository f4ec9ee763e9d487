// Finite-difference helpers for the gradient checks of core/field and core/volume.
//
// Our kernels are float32, so the checks use central differences in float with a 5-point stencil
// (error O(h⁴)), the loss accumulated in double, and compare whole gradient vectors:
//   ‖g_fd − g_analytic‖₂ / max(‖g_analytic‖₂, floor) < tol.
// Step and tolerance are chosen per test and written beside it; the default is h = 1e-3 (inputs
// of order 1) and tol = 1e-3.
#pragma once

#include <cmath>
#include <functional>
#include <vector>

namespace plantnerf::testing {

// dL/dp by the 5-point stencil, perturbing *p in place (restored afterwards).
inline double FiniteDifference(const std::function<double()>& loss, float* p, float h) {
  const float saved = *p;
  auto at = [&](float offset) {
    *p = saved + offset;
    return loss();
  };
  // The actually representable steps, so rounding of saved + h does not bias the estimate.
  const double h1 = static_cast<double>(saved + h) - saved;
  const double h2 = static_cast<double>(saved + 2 * h) - saved;
  const double fp1 = at(h), fm1 = at(-h), fp2 = at(2 * h), fm2 = at(-2 * h);
  *p = saved;
  (void)h2;
  return (8.0 * (fp1 - fm1) - (fp2 - fm2)) / (12.0 * h1);
}

// Relative L2 error between two gradient vectors (floor avoids dividing by ~0).
inline double RelativeError(const std::vector<double>& fd, const std::vector<double>& analytic,
                            double floor = 1e-6) {
  double diff = 0.0, norm = 0.0;
  for (size_t i = 0; i < fd.size(); ++i) {
    diff += (fd[i] - analytic[i]) * (fd[i] - analytic[i]);
    norm += analytic[i] * analytic[i];
  }
  return std::sqrt(diff) / std::max(std::sqrt(norm), floor);
}

// Directional check of a whole gradient g of L w.r.t. `params` along unit direction v:
// applies params ± t·v (in float), and returns |ΔL/2t − g·Δp/2t| / ‖g‖ where Δp is the change
// actually applied (so float rounding of the perturbation is not mistaken for an error). Used
// where many float outputs add up and single-coordinate differences drown in rounding.
inline double DirectionalError(const std::function<double()>& loss, std::vector<float>* params,
                               const std::vector<float>& g, const std::vector<double>& v,
                               float t) {
  const std::vector<float> saved = *params;
  std::vector<float> plus(saved), minus(saved);
  double g_norm = 0.0, g_dot = 0.0;
  for (size_t i = 0; i < saved.size(); ++i) {
    plus[i] = static_cast<float>(saved[i] + t * v[i]);
    minus[i] = static_cast<float>(saved[i] - t * v[i]);
    g_dot += static_cast<double>(g[i]) * (static_cast<double>(plus[i]) - minus[i]);
    g_norm += static_cast<double>(g[i]) * g[i];
  }
  *params = plus;
  const double lp = loss();
  *params = minus;
  const double lm = loss();
  *params = saved;
  const double fd = (lp - lm) / (2.0 * t);
  const double an = g_dot / (2.0 * t);
  return std::abs(fd - an) / std::max(std::sqrt(g_norm), 1e-12);
}

}  // namespace plantnerf::testing
