// CUDA kernels of the training step besides the field: Adam (dense and lazy/sparse, the float
// operations of core/train/adam.cc) and volume compositing forward/backward (the per-ray loops of
// core/volume/compositing.cc, one thread per ray). See kernels.h.
#include <cuda_runtime.h>

#include <cstdint>

#include "core/field/cuda/kernels.h"

namespace plantnerf::cuda {
namespace {

constexpr int kThreads = 256;

int Blocks(int64_t n) { return static_cast<int>((n + kThreads - 1) / kThreads); }

__device__ inline void AdamApply(const AdamParams& u, float* p, float g, float* m, float* v) {
  g += u.l2 * *p;
  *m = u.beta1 * *m + u.one_minus_beta1 * g;
  *v = u.beta2 * *v + u.one_minus_beta2 * g * g;
  const float denom = sqrtf(*v * u.inv_bias2) + u.epsilon;
  *p -= u.step_size * *m / denom + u.decoupled * *p;
}

__global__ void AdamDenseKernel(AdamParams u, float* __restrict__ values,
                                const float* __restrict__ grads, float* __restrict__ m,
                                float* __restrict__ v, int64_t size) {
  const int64_t i = blockIdx.x * int64_t{blockDim.x} + threadIdx.x;
  if (i < size) AdamApply(u, values + i, grads[i], m + i, v + i);
}

// One thread per (row, feature); rows without their touched bit are left alone.
__global__ void AdamSparseKernel(AdamParams u, float* __restrict__ values,
                                 const float* __restrict__ grads, float* __restrict__ m,
                                 float* __restrict__ v, const uint32_t* __restrict__ bits,
                                 int64_t rows, int row_size) {
  const int64_t i = blockIdx.x * int64_t{blockDim.x} + threadIdx.x;
  if (i >= rows * row_size) return;
  const int64_t row = i / row_size;
  if (((bits[row >> 5] >> (row & 31)) & 1u) == 0) return;
  AdamApply(u, values + i, grads[i], m + i, v + i);
}

__device__ inline float OpticalDepth(float sigma, float delta) {
  const float s = sigma > 0.0f ? sigma : 0.0f;  // NaN → 0
  return fminf(s * delta, 1e4f);
}

__global__ void CompositeForwardKernel(const int64_t* __restrict__ ray_begin, int64_t rays,
                                       const float* __restrict__ sigma,
                                       const float* __restrict__ rgb, const float* __restrict__ dt,
                                       const float* __restrict__ background,
                                       float* __restrict__ color, float* __restrict__ opacity,
                                       float* __restrict__ weights) {
  const int64_t r = blockIdx.x * int64_t{blockDim.x} + threadIdx.x;
  if (r >= rays) return;
  float T = 1.0f, c0 = 0.0f, c1 = 0.0f, c2 = 0.0f;
  for (int64_t i = ray_begin[r]; i < ray_begin[r + 1]; ++i) {
    const float tau = OpticalDepth(sigma[i], fmaxf(dt[i], 0.0f));
    const float alpha = -expm1f(-tau);
    const float w = T * alpha;
    weights[i] = w;
    c0 += w * rgb[3 * i];
    c1 += w * rgb[3 * i + 1];
    c2 += w * rgb[3 * i + 2];
    T *= expf(-tau);
  }
  color[3 * r] = c0 + T * background[0];
  color[3 * r + 1] = c1 + T * background[1];
  color[3 * r + 2] = c2 + T * background[2];
  opacity[r] = 1.0f - T;
}

// dL/dτ_k = T_{k+1} v_k − Σ_{i>k} w_i v_i − T_end v_bg with v_i = g·c_i (colour loss only).
__global__ void CompositeBackwardKernel(const int64_t* __restrict__ ray_begin, int64_t rays,
                                        const float* __restrict__ sigma,
                                        const float* __restrict__ rgb,
                                        const float* __restrict__ dt,
                                        const float* __restrict__ background,
                                        const float* __restrict__ opacity,
                                        const float* __restrict__ weights,
                                        const float* __restrict__ d_color,
                                        float* __restrict__ d_sigma, float* __restrict__ d_rgb) {
  const int64_t r = blockIdx.x * int64_t{blockDim.x} + threadIdx.x;
  if (r >= rays) return;
  const int64_t b = ray_begin[r], e = ray_begin[r + 1];
  const float g0 = d_color[3 * r], g1 = d_color[3 * r + 1], g2 = d_color[3 * r + 2];
  const float T_end = 1.0f - opacity[r];
  const float v_bg = g0 * background[0] + g1 * background[1] + g2 * background[2];
  double total = 0.0;
  for (int64_t i = b; i < e; ++i)
    total += static_cast<double>(weights[i]) *
             (g0 * rgb[3 * i] + g1 * rgb[3 * i + 1] + g2 * rgb[3 * i + 2]);
  double prefix = 0.0;
  float T = 1.0f;
  for (int64_t i = b; i < e; ++i) {
    const float w = weights[i];
    const float v = g0 * rgb[3 * i] + g1 * rgb[3 * i + 1] + g2 * rgb[3 * i + 2];
    const float delta = fmaxf(dt[i], 0.0f);
    const float tau = OpticalDepth(sigma[i], delta);
    const float T_next = T * expf(-tau);
    prefix += static_cast<double>(w) * v;
    const float suffix = static_cast<float>(total - prefix);
    const float d_tau = T_next * v - suffix - T_end * v_bg;
    const bool active = sigma[i] >= 0.0f && sigma[i] * delta < 1e4f;
    d_sigma[i] = active ? d_tau * delta : 0.0f;
    d_rgb[3 * i] = w * g0;
    d_rgb[3 * i + 1] = w * g1;
    d_rgb[3 * i + 2] = w * g2;
    T = T_next;
  }
}

}  // namespace

void LaunchAdamDense(const AdamParams& adam, float* values, const float* grads, float* m,
                     float* v, int64_t size) {
  if (size <= 0) return;
  AdamDenseKernel<<<Blocks(size), kThreads>>>(adam, values, grads, m, v, size);
}

void LaunchAdamSparse(const AdamParams& adam, float* values, const float* grads, float* m,
                      float* v, const uint32_t* touched_bits, int64_t rows, int row_size) {
  if (rows <= 0) return;
  AdamSparseKernel<<<Blocks(rows * row_size), kThreads>>>(adam, values, grads, m, v,
                                                           touched_bits, rows, row_size);
}

void LaunchCompositeForward(const int64_t* ray_begin, int64_t rays, const float* sigma,
                            const float* rgb, const float* dt, const float* background,
                            float* color, float* opacity, float* weights) {
  if (rays <= 0) return;
  CompositeForwardKernel<<<Blocks(rays), kThreads>>>(ray_begin, rays, sigma, rgb, dt, background,
                                                      color, opacity, weights);
}

void LaunchCompositeBackward(const int64_t* ray_begin, int64_t rays, const float* sigma,
                             const float* rgb, const float* dt, const float* background,
                             const float* opacity, const float* weights, const float* d_color,
                             float* d_sigma, float* d_rgb) {
  if (rays <= 0) return;
  CompositeBackwardKernel<<<Blocks(rays), kThreads>>>(ray_begin, rays, sigma, rgb, dt,
                                                       background, opacity, weights, d_color,
                                                       d_sigma, d_rgb);
}

}  // namespace plantnerf::cuda
