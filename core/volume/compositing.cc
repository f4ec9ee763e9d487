#include "core/volume/compositing.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include "core/util/check.h"
#include "core/util/threads.h"

namespace plantnerf {

namespace {

void ForRays(ThreadPool* pool, int64_t n_rays, const std::function<void(int64_t, int64_t)>& fn) {
  if (pool == nullptr || pool->num_threads() == 1 || n_rays < 256) {
    fn(0, n_rays);
  } else {
    pool->ParallelFor(0, n_rays, [&](int64_t b, int64_t e, int) { fn(b, e); });
  }
}

// σ·δ with NaN/negative σ treated as 0 and δ ≥ 0.
inline float OpticalDepth(float sigma, float t0, float t1) {
  const float delta = std::max(t1 - t0, 0.0f);
  const float s = sigma > 0.0f ? sigma : 0.0f;  // NaN → 0
  return std::min(s * delta, 1e4f);
}

}  // namespace

void CompositeForward(const CompositeInput& in, RayOutput* out, ThreadPool* pool) {
  THROW_CHECK(in.offsets != nullptr);
  const int64_t n_rays = in.n_rays;
  const int64_t n_samples = in.offsets[n_rays];
  out->rgb.resize(3 * n_rays);
  out->u_al.resize(n_rays);
  out->depth.resize(n_rays);
  out->opacity.resize(n_rays);
  out->weights.resize(n_samples);
  out->transmittance_end.resize(n_rays);
  ForRays(pool, n_rays, [&](int64_t rb, int64_t re) {
    for (int64_t r = rb; r < re; ++r) {
      const float* bg = in.background_per_ray ? in.background_per_ray + 3 * r : in.background;
      float T = 1.0f, c0 = 0, c1 = 0, c2 = 0, beta = 0, depth = 0;
      for (int64_t i = in.offsets[r]; i < in.offsets[r + 1]; ++i) {
        const float tau = OpticalDepth(in.sigma[i], in.t_start[i], in.t_end[i]);
        const float alpha = -std::expm1(-tau);
        const float w = T * alpha;
        out->weights[i] = w;
        c0 += w * in.rgb[3 * i];
        c1 += w * in.rgb[3 * i + 1];
        c2 += w * in.rgb[3 * i + 2];
        if (in.beta) beta += w * in.beta[i];
        depth += w * 0.5f * (in.t_start[i] + in.t_end[i]);
        T *= std::exp(-tau);
      }
      const float opacity = 1.0f - T;
      out->rgb[3 * r] = c0 + T * bg[0];
      out->rgb[3 * r + 1] = c1 + T * bg[1];
      out->rgb[3 * r + 2] = c2 + T * bg[2];
      out->u_al[r] = beta + in.beta_min;
      out->depth[r] = depth;
      out->opacity[r] = opacity;
      out->transmittance_end[r] = T;
    }
  });
}

void CompositeBackward(const CompositeInput& in, const RayOutput& fwd, const CompositeGrad& grad,
                       SampleGrad* out, ThreadPool* pool) {
  const int64_t n_rays = in.n_rays;
  const int64_t n_samples = in.offsets[n_rays];
  out->d_sigma.resize(n_samples);
  out->d_rgb.resize(3 * n_samples);
  out->d_beta.resize(n_samples);
  // Every output is Q = Σ w_i q_i (+ T_end q_bg for colour). With τ_k = σ_k δ_k and
  // w_i = T_i − T_{i+1}: dw_k/dτ_k = T_{k+1}, dw_i/dτ_k = −w_i (i > k), dT_end/dτ_k = −T_end.
  // Folding the upstream gradients into one value per sample, v_i = Σ_Q g_Q q_{Q,i} (+ dL/dw_i):
  //   dL/dτ_k = T_{k+1} v_k − Σ_{i>k} w_i v_i − T_end v_bg.
  ForRays(pool, n_rays, [&](int64_t rb, int64_t re) {
    for (int64_t r = rb; r < re; ++r) {
      const int64_t b = in.offsets[r], e = in.offsets[r + 1];
      const float* bg = in.background_per_ray ? in.background_per_ray + 3 * r : in.background;
      const float g0 = grad.d_rgb ? grad.d_rgb[3 * r] : 0.0f;
      const float g1 = grad.d_rgb ? grad.d_rgb[3 * r + 1] : 0.0f;
      const float g2 = grad.d_rgb ? grad.d_rgb[3 * r + 2] : 0.0f;
      const float gb = grad.d_u_al ? grad.d_u_al[r] : 0.0f;
      const float gd = grad.d_depth ? grad.d_depth[r] : 0.0f;
      const float go = grad.d_opacity ? grad.d_opacity[r] : 0.0f;
      const float T_end = fwd.transmittance_end[r];
      const float v_bg = g0 * bg[0] + g1 * bg[1] + g2 * bg[2];
      // Total S = Σ w_i v_i, then walk forward keeping the suffix Σ_{i>k} w_i v_i = S − prefix.
      auto value = [&](int64_t i) {
        float v = g0 * in.rgb[3 * i] + g1 * in.rgb[3 * i + 1] + g2 * in.rgb[3 * i + 2] +
                  gd * 0.5f * (in.t_start[i] + in.t_end[i]) + go;
        if (in.beta) v += gb * in.beta[i];
        if (grad.d_weights) v += grad.d_weights[i];
        return v;
      };
      double total = 0.0;
      for (int64_t i = b; i < e; ++i) total += static_cast<double>(fwd.weights[i]) * value(i);
      double prefix = 0.0;
      float T = 1.0f;
      for (int64_t i = b; i < e; ++i) {
        const float w = fwd.weights[i];
        const float v = value(i);
        const float tau = OpticalDepth(in.sigma[i], in.t_start[i], in.t_end[i]);
        const float T_next = T * std::exp(-tau);
        prefix += static_cast<double>(w) * v;
        const float suffix = static_cast<float>(total - prefix);
        const float d_tau = T_next * v - suffix - T_end * v_bg;
        const float delta = std::max(in.t_end[i] - in.t_start[i], 0.0f);
        // σ ≤ 0 (or NaN) was treated as 0 and clamped: gradient only where σ·δ was in range.
        const bool active = in.sigma[i] >= 0.0f && in.sigma[i] * delta < 1e4f;
        out->d_sigma[i] = active ? d_tau * delta : 0.0f;
        out->d_rgb[3 * i] = w * g0;
        out->d_rgb[3 * i + 1] = w * g1;
        out->d_rgb[3 * i + 2] = w * g2;
        out->d_beta[i] = in.beta ? w * gb : 0.0f;
        T = T_next;
      }
    }
  });
}

double DistortionLoss(const int64_t* offsets, int64_t n_rays, const float* weights,
                      const float* t_start, const float* t_end, bool normalize_t,
                      std::vector<float>* d_weights) {
  const int64_t n_samples = offsets[n_rays];
  if (d_weights) d_weights->assign(n_samples, 0.0f);
  int64_t rays_with_samples = 0;
  for (int64_t r = 0; r < n_rays; ++r) rays_with_samples += offsets[r + 1] > offsets[r];
  if (rays_with_samples == 0) return 0.0;
  const double inv_rays = 1.0 / static_cast<double>(rays_with_samples);
  double loss = 0.0;
  for (int64_t r = 0; r < n_rays; ++r) {
    const int64_t b = offsets[r], e = offsets[r + 1];
    if (e <= b) continue;
    double t0 = 0.0, scale = 1.0;
    if (normalize_t) {
      t0 = t_start[b];
      const double span = static_cast<double>(t_end[e - 1]) - t0;
      scale = span > 0.0 ? 1.0 / span : 0.0;
    }
    // L = 2 Σ_i w_i Σ_{j<i} w_j (m_i − m_j) + 1/3 Σ w_i² δ_i   (m sorted along the ray).
    double w_prefix = 0.0, wm_prefix = 0.0, ray_loss = 0.0;
    double w_total = 0.0, wm_total = 0.0;
    for (int64_t i = b; i < e; ++i) {
      const double m = (0.5 * (t_start[i] + t_end[i]) - t0) * scale;
      w_total += weights[i];
      wm_total += weights[i] * m;
    }
    for (int64_t i = b; i < e; ++i) {
      const double w = weights[i];
      const double m = (0.5 * (t_start[i] + t_end[i]) - t0) * scale;
      const double delta = (static_cast<double>(t_end[i]) - t_start[i]) * scale;
      ray_loss += 2.0 * w * (m * w_prefix - wm_prefix) + w * w * delta / 3.0;
      if (d_weights) {
        // dL/dw_k = 2 Σ_j w_j |m_k − m_j| + 2/3 w_k δ_k.
        const double w_after = w_total - w_prefix - w;
        const double wm_after = wm_total - wm_prefix - w * m;
        const double g = 2.0 * (m * w_prefix - wm_prefix + wm_after - m * w_after) +
                         2.0 / 3.0 * w * delta;
        (*d_weights)[i] = static_cast<float>(g * inv_rays);
      }
      w_prefix += w;
      wm_prefix += w * m;
    }
    loss += ray_loss;
  }
  return loss * inv_rays;
}

}  // namespace plantnerf
