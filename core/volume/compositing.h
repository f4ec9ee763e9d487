// Volume rendering (compositing) forward and backward, and the mip-NeRF 360 distortion loss.
//
// A batch of rays is flat: ray r owns samples [offsets[r], offsets[r+1]) of every per-sample
// array (offsets has n_rays + 1 entries, offsets[0] = 0). Samples of a ray are sorted by t and are
// intervals [t_start, t_end] (same length unit as σ: the unit box, see sampling.h).
//
// Per sample i of a ray: δ_i = t_end − t_start, α_i = 1 − exp(−σ_i δ_i),
// T_i = exp(−Σ_{j<i} σ_j δ_j), w_i = T_i α_i. Per ray:
//   colour  = Σ w_i c_i + (1 − opacity)·background
//   u_al    = Σ w_i β_i + beta_min          (β_min floor: never 0, also for rays that miss)
//   depth   = Σ w_i (t_start_i + t_end_i)/2 (not normalised by opacity)
//   opacity = Σ w_i
#pragma once

#include <cstdint>
#include <vector>

namespace plantnerf {

class ThreadPool;

// Per-sample inputs of compositing (pointers into flat arrays; not owned).
struct CompositeInput {
  const int64_t* offsets = nullptr;  // n_rays + 1
  int64_t n_rays = 0;
  const float* sigma = nullptr;    // n_samples
  const float* rgb = nullptr;      // n_samples×3
  const float* beta = nullptr;     // n_samples (may be null: u_al = beta_min)
  const float* t_start = nullptr;  // n_samples
  const float* t_end = nullptr;    // n_samples
  float background[3] = {0, 0, 0};  // colour behind the scene
  const float* background_per_ray = nullptr;  // optional n_rays×3, overrides `background`
  float beta_min = 0.0f;           // floor added to u_al
};

// Per-ray outputs (and the per-sample weights, kept for backward and the distortion loss).
struct RayOutput {
  std::vector<float> rgb;      // n_rays×3
  std::vector<float> u_al;     // n_rays
  std::vector<float> depth;    // n_rays
  std::vector<float> opacity;  // n_rays
  std::vector<float> weights;  // n_samples: w_i
  std::vector<float> transmittance_end;  // n_rays: T after the last sample (= 1 − opacity)
};

// Upstream gradients for backward: any pointer may be null (zeros).
struct CompositeGrad {
  const float* d_rgb = nullptr;      // n_rays×3: dL/dcolour
  const float* d_u_al = nullptr;     // n_rays
  const float* d_depth = nullptr;    // n_rays
  const float* d_opacity = nullptr;  // n_rays
  const float* d_weights = nullptr;  // n_samples: dL/dw_i from a loss on weights (distortion)
};

// Per-sample gradients written by backward (arrays resized to n_samples / n_samples×3).
struct SampleGrad {
  std::vector<float> d_sigma;  // n_samples
  std::vector<float> d_rgb;    // n_samples×3
  std::vector<float> d_beta;   // n_samples
};

// Composites every ray. `pool` may be null. Rays with no samples give the background, u_al =
// beta_min, depth 0, opacity 0.
void CompositeForward(const CompositeInput& in, RayOutput* out, ThreadPool* pool = nullptr);

// dL/d(per-sample σ, rgb, β) from the per-ray upstream gradients (and dL/dw). `fwd` is the output
// of CompositeForward on the same input. Samples of rays with no samples get nothing; samples
// with zero weight get zero colour/β gradient.
void CompositeBackward(const CompositeInput& in, const RayOutput& fwd, const CompositeGrad& grad,
                       SampleGrad* out, ThreadPool* pool = nullptr);

// The mip-NeRF 360 distortion loss of one batch (Barron et al. 2022, Eq. 15, O(n) per ray):
//   L_r = Σ_{i,j} w_i w_j |m_i − m_j| + 1/3 Σ_i w_i² δ_i,  m = interval midpoint,
// with t normalised per ray to [0,1] over [t_start of first sample, t_end of last sample] when
// `normalize_t` (scale-free), else in the units of t. Returns the mean of L_r over rays that have
// samples (0 when none) and, when d_weights is non-null, writes dL/dw_i for the mean (n_samples).
double DistortionLoss(const int64_t* offsets, int64_t n_rays, const float* weights,
                      const float* t_start, const float* t_end, bool normalize_t,
                      std::vector<float>* d_weights);

}  // namespace plantnerf
