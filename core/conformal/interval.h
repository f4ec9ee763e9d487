// Conformal intervals. For a ray with prediction ĉ and uncertainty U (a variance), the interval
// at scale q is the ball
//
//   { c : ‖c − ĉ‖ ≤ q·sqrt(U + ε) },
//
// with half-width (radius) h = q·sqrt(U + ε). q is q̂(α) for the calibrated method
// (core/conformal/quantile.h), the plant-level threshold λ̂ (risk_control.h), or the Gaussian
// radius of the uncalibrated baseline (baselines.h). q = +∞ gives h = +∞ everywhere: "too few
// calibration scores for this α", which a viewer must show as such.
#pragma once

#include <span>

namespace plantnerf {
class ThreadPool;
}

namespace plantnerf::conformal {

// h = q·sqrt(max(U, 0) + ε); +∞ when q = +∞.
double HalfWidth(double q, double u, double epsilon);

// Fills `half_width[i]` = q·sqrt(max(u[i], 0) + ε) for a whole map (e.g. an 800×800 view of
// U_total), vectorised, split over `pool` when given. Sizes must match (InvariantError
// otherwise); ε must be > 0. With q = +∞ every entry is +∞. This is the α slider's work together
// with ConformalQuantile::Quantile (bench/conformal_bench.cc: ≤ 5 ms for 800×800).
void FillHalfWidthMap(std::span<const float> u, double q, double epsilon,
                      std::span<float> half_width, ThreadPool* pool = nullptr);

// True when the true colour lies in the ball around the prediction: ‖c − ĉ‖ ≤ q·sqrt(U + ε).
// `pred_rgb` and `true_rgb` point at 3 floats.
bool InInterval(const float* pred_rgb, const float* true_rgb, double u, double q, double epsilon);

}  // namespace plantnerf::conformal
