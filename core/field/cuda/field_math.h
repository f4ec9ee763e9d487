// The per-sample arithmetic of the CUDA field kernels (field_kernels.cu), written once for the
// device and the host: nvcc compiles it into the kernels; the host compiler compiles the same
// functions into tests/core/field/cuda_math_test.cc, which runs them sample by sample on the
// CPU and checks them against the CPU field on every build, GPU or not. So the indexing, the
// layouts, the masks and the weight-gradient GEMM calls are checked even where no GPU exists;
// what a GPU adds is the launch configuration, shared memory and atomics.
//
// Layouts are those of kernels.h (activations feature-major: feature j of sample s at j·n + s).
#pragma once

#include <cmath>
#include <cstdint>

#include "core/field/cuda/kernels.h"
#include "core/field/spherical_harmonics.h"

#ifdef __CUDACC__
#define PN_HD __host__ __device__
#else
#define PN_HD
#endif

namespace plantnerf::cuda::math {

constexpr float kTruncExpMax = 15.0f;

PN_HD inline float ClampUnit(float v) { return v >= 0.0f ? (v <= 1.0f ? v : 1.0f) : 0.0f; }
PN_HD inline float Softplus(float x) { return x > 20.0f ? x : log1pf(expf(x)); }
PN_HD inline float Sigmoid(float x) { return 1.0f / (1.0f + expf(-x)); }

// Products and differences that must not be contracted into an FMA (they decide table cells).
PN_HD inline float MulRn(float a, float b) {
#ifdef __CUDA_ARCH__
  return __fmul_rn(a, b);
#else
  return a * b;
#endif
}
PN_HD inline float SubRn(float a, float b) {
#ifdef __CUDA_ARCH__
  return __fsub_rn(a, b);
#else
  return a - b;
#endif
}

// core/field/mlp.cc Mix64.
PN_HD inline uint64_t Mix64(uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// The dropout mask word of `sample` at hidden layer `layer` (Mlp::RowMask with one word).
PN_HD inline uint64_t MaskWord(const DropoutParams& d, int layer, int64_t sample) {
  if (d.kind == 2) return d.fixed[layer];
  const uint64_t salt = Mix64(d.seed ^ (0x51ed27ull * static_cast<uint64_t>(layer + 1)));
  const uint64_t h = Mix64(salt + static_cast<uint64_t>(sample));
  return d.pool[static_cast<int64_t>(layer) * kMaskPoolSize + (h & (kMaskPoolSize - 1))];
}

// The cell of x at a level of `res` cells per axis.
struct Cell {
  uint32_t c[3];
  float f[3];
};

PN_HD inline Cell MakeCell(const float* x, int res) {
  Cell cell;
  for (int a = 0; a < 3; ++a) {
    const float p = MulRn(ClampUnit(x[a]), static_cast<float>(res));
    int i = static_cast<int>(p);
    i = i < res ? i : res - 1;
    cell.c[a] = static_cast<uint32_t>(i);
    cell.f[a] = SubRn(p, static_cast<float>(i));
  }
  return cell;
}

// Corner `corner` of the cell: row within the level and trilinear weight (encoding.cc).
PN_HD inline void Corner(const Cell& cell, int corner, int res, bool dense, uint32_t size,
                         uint32_t* index, float* weight) {
  const uint32_t ox = corner & 1, oy = (corner >> 1) & 1, oz = (corner >> 2) & 1;
  const uint32_t ix = cell.c[0] + ox, iy = cell.c[1] + oy, iz = cell.c[2] + oz;
  const uint32_t stride = static_cast<uint32_t>(res) + 1;
  *index = dense ? ix + stride * (iy + stride * iz)
                 : (ix ^ (iy * 2654435761u) ^ (iz * 805459861u)) & (size - 1);
  const float wx = ox ? cell.f[0] : 1.0f - cell.f[0];
  const float wy = oy ? cell.f[1] : 1.0f - cell.f[1];
  const float wz = oz ? cell.f[2] : 1.0f - cell.f[2];
  *weight = MulRn(MulRn(wx, wy), wz);
}

// Encoding of sample s at level l (pos: clamped n×3) into enc (feature-major).
PN_HD inline void EncodeSample(const HashGridParams& grid, const float* table, const float* pos,
                               int64_t n, int64_t s, int l, float* enc) {
  const int F = grid.features;
  const float lw = grid.weight[l];
  float acc[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  if (lw != 0.0f) {
    const int res = grid.resolution[l];
    const Cell cell = MakeCell(pos + 3 * s, res);
    const float* tl = table + static_cast<int64_t>(grid.offset[l]) * F;
    for (int k = 0; k < 8; ++k) {
      uint32_t index;
      float w;
      Corner(cell, k, res, grid.dense[l] != 0, grid.size[l], &index, &w);
      const float* e = tl + static_cast<int64_t>(F) * index;
      for (int f = 0; f < 8; ++f)
        if (f < F) acc[f] += w * e[f];
    }
  }
  for (int f = 0; f < 8; ++f)
    if (f < F) enc[static_cast<int64_t>(l * F + f) * n + s] = lw * acc[f];
}

// Table gradient of sample s at level l: calls add(float* dst, value) for each corner feature
// and touch(row) for each touched row (atomics on the device).
template <typename Add, typename Touch>
PN_HD inline void EncodeBackwardSample(const HashGridParams& grid, const float* pos,
                                       const float* d_enc, int64_t n, int64_t s, int l,
                                       float* grads, Add add, Touch touch) {
  const int F = grid.features;
  const float lw = grid.weight[l];
  if (lw == 0.0f) return;
  float g[8];
  bool any = false;
  for (int f = 0; f < 8; ++f) {
    g[f] = f < F ? d_enc[static_cast<int64_t>(l * F + f) * n + s] : 0.0f;
    any |= g[f] != 0.0f;
  }
  if (!any) return;  // as the CPU: a zero gradient does not touch the rows
  const int res = grid.resolution[l];
  const Cell cell = MakeCell(pos + 3 * s, res);
  for (int k = 0; k < 8; ++k) {
    uint32_t index;
    float w;
    Corner(cell, k, res, grid.dense[l] != 0, grid.size[l], &index, &w);
    const uint32_t row = grid.offset[l] + index;
    const float lw_w = lw * w;
    for (int f = 0; f < 8; ++f)
      if (f < F) add(grads + static_cast<int64_t>(row) * F + f, lw_w * g[f]);
    touch(row);
  }
}

// y[0, out) = x[0, in) · W + b, W (in × out row-major).
PN_HD inline void Dense(const float* x, int in, const float* w, const float* b, int out, float* y) {
  float acc[kMaxWidth];
#ifdef __CUDA_ARCH__
#pragma unroll
#endif
  for (int j = 0; j < kMaxWidth; ++j) acc[j] = 0.0f;
  for (int i = 0; i < in; ++i) {
    const float xi = x[i];
    const float* wi = w + i * out;
#ifdef __CUDA_ARCH__
#pragma unroll
#endif
    for (int j = 0; j < kMaxWidth; ++j)
      if (j < out) acc[j] = fmaf(xi, wi[j], acc[j]);
  }
#ifdef __CUDA_ARCH__
#pragma unroll
#endif
  for (int j = 0; j < kMaxWidth; ++j)
    if (j < out) y[j] = acc[j] + b[j];
}

// ReLU (a NaN stays NaN, as std::max(NaN, 0)), then dropout: bit j of `word` keeps unit j.
PN_HD inline void ReluDropout(float* y, int out, bool masked, uint64_t word, float scale) {
  for (int j = 0; j < out; ++j) {
    float v = y[j] > 0.0f ? y[j] : 0.0f;
    if (y[j] != y[j]) v = y[j];
    if (masked) v *= static_cast<float>((word >> j) & 1u) * scale;
    y[j] = v;
  }
}

// One MLP's hidden layers and output layer on x (overwritten as scratch); each hidden layer's
// output is stored feature-major at hidden + l·H·n (when hidden is not null); the output to y.
PN_HD inline void MlpForward(const MlpParams& p, const DropoutParams& d, const float* weights,
                             float* x, int64_t s, int64_t n, float* hidden, float* y) {
  float buf[kMaxWidth];
  float* cur = x;
  int in = p.input_dim;
  for (int l = 0; l < p.num_hidden; ++l) {
    float* dst = (cur == x) ? buf : x;
    Dense(cur, in, weights + p.w_offset[l], weights + p.b_offset[l], p.hidden_dim, dst);
    const bool masked = d.kind != 0;
    ReluDropout(dst, p.hidden_dim, masked, masked ? MaskWord(d, l, s) : 0, d.scale);
    if (hidden != nullptr) {
      float* h = hidden + static_cast<int64_t>(l) * p.hidden_dim * n;
      for (int j = 0; j < p.hidden_dim; ++j) h[j * n + s] = dst[j];
    }
    cur = dst;
    in = p.hidden_dim;
  }
  const int L = p.num_hidden;
  Dense(cur, in, weights + p.w_offset[L], weights + p.b_offset[L], p.output_dim, y);
}

// Unit direction, or +z for zero / non-finite input (dual_head_field.cc).
PN_HD inline void SafeDirection(const float* d, float* out) {
  const double n2 = double(d[0]) * d[0] + double(d[1]) * d[1] + double(d[2]) * d[2];
  if (!(n2 > 1e-30 && n2 < 1e300)) {
    out[0] = out[1] = 0.0f;
    out[2] = 1.0f;
    return;
  }
  const double inv = 1.0 / sqrt(n2);
  for (int a = 0; a < 3; ++a) out[a] = static_cast<float>(d[a] * inv);
}

// Real SH of degree 4 (the CPU field's basis, core/field/spherical_harmonics.h).
PN_HD inline void SphericalHarmonics16(const float* dir, float* o) { SphericalHarmonics16Of(dir, o); }

// The fused forward of sample s: trunk, heads, (unless trunk_only) SH + colour MLP + sigmoid.
PN_HD inline void ForwardSample(const FieldParams& p, const FieldBuffers& b, const float* trunk_w,
                                const float* color_w, int64_t s, int64_t n, bool trunk_only) {
  float x[kMaxWidth];
  for (int i = 0; i < p.trunk.input_dim; ++i) x[i] = b.enc[static_cast<int64_t>(i) * n + s];
  float raw[kMaxWidth];
  MlpForward(p.trunk, p.trunk_dropout, trunk_w, x, s, n, b.trunk_hidden, raw);
  const int O = p.trunk.output_dim;
  if (b.trunk_out != nullptr)
    for (int j = 0; j < O; ++j) b.trunk_out[static_cast<int64_t>(j) * n + s] = raw[j];
  const float sigma = p.trunc_exp ? expf(fminf(raw[0], kTruncExpMax)) : Softplus(raw[0]);
  const float beta = fminf(p.beta_min + Softplus(raw[1]), p.beta_max);
  if (b.sigma != nullptr) b.sigma[s] = sigma;
  if (b.beta != nullptr) b.beta[s] = beta;
  if (trunk_only) return;
  float cin[kMaxWidth];
  for (int k = 0; k < p.geo_dim; ++k) cin[k] = raw[p.geo_begin + k];
  float dir[3];
  SafeDirection(b.directions + 3 * s, dir);
  SphericalHarmonics16(dir, cin + p.geo_dim);
  const int C = p.color.input_dim;
  for (int k = 0; k < C; ++k) b.color_in[static_cast<int64_t>(k) * n + s] = cin[k];
  float logits[kMaxWidth];
  MlpForward(p.color, p.color_dropout, color_w, cin, s, n, b.color_hidden, logits);
  for (int k = 0; k < 3; ++k) {
    const float v = logits[k];
    const float c = v == v ? Sigmoid(v) : 0.5f;
    b.rgb_act[static_cast<int64_t>(k) * n + s] = c;
    b.out_rgb[3 * s + k] = c;
  }
}

// Back-propagates `d` (the output layer's pre-activation gradient, output_dim floats; used as
// scratch) through an MLP: stores each layer's pre-activation gradient feature-major at d_store
// (hidden layer l at l·H·n, the output layer at num_hidden·H·n) and writes dL/dx of the first
// dx_cols inputs into dx.
PN_HD inline void MlpBackward(const MlpParams& p, float scale, const float* weights,
                              const float* hidden, float* d, int64_t s, int64_t n, float* d_store,
                              float* dx, int dx_cols) {
  const int H = p.hidden_dim, L = p.num_hidden;
  {
    float* store = d_store + static_cast<int64_t>(L) * H * n;
    for (int j = 0; j < p.output_dim; ++j) store[j * n + s] = d[j];
  }
  float next[kMaxWidth];
  int out = p.output_dim;
  for (int l = L; l >= 0; --l) {
    const float* w = weights + p.w_offset[l];
    const int rows = l == 0 ? dx_cols : H;
    float* dst = l == 0 ? dx : next;
    for (int i = 0; i < rows; ++i) {
      const float* wi = w + i * out;
      float acc = 0.0f;
#ifdef __CUDA_ARCH__
#pragma unroll
#endif
      for (int j = 0; j < kMaxWidth; ++j)
        if (j < out) acc = fmaf(d[j], wi[j], acc);
      dst[i] = acc;
    }
    if (l == 0) break;
    // dL/dH_{l−1} → dL/dY_{l−1}: H > 0 ⇔ ReLU active and unit kept.
    const float* h = hidden + static_cast<int64_t>(l - 1) * H * n;
    float* store = d_store + static_cast<int64_t>(l - 1) * H * n;
    for (int i = 0; i < H; ++i) {
      const float g = h[i * n + s] > 0.0f ? next[i] * scale : 0.0f;
      d[i] = g;
      store[i * n + s] = g;
    }
    out = H;
  }
}

// The fused backward of sample s: sigmoid, colour MLP, heads, trunk, down to d_enc.
PN_HD inline void BackwardSample(const FieldParams& p, const FieldBuffers& b,
                                 const float* trunk_w, const float* color_w, int64_t s, int64_t n,
                                 const float* d_sigma, const float* d_rgb, const float* d_beta) {
  float d[kMaxWidth];
  for (int k = 0; k < 3; ++k) {
    const float c = b.rgb_act[static_cast<int64_t>(k) * n + s];
    const float g = d_rgb != nullptr ? d_rgb[3 * s + k] : 0.0f;
    d[k] = g * c * (1.0f - c);
  }
  float d_geo[kMaxWidth];
  MlpBackward(p.color, p.color_dropout.scale, color_w, b.color_hidden, d, s, n, b.color_d, d_geo,
              p.geo_dim);
  const int O = p.trunk.output_dim;
  float dt[kMaxWidth];
  for (int j = 0; j < O; ++j) dt[j] = 0.0f;
  for (int k = 0; k < p.geo_dim; ++k) dt[p.geo_begin + k] += d_geo[k];
  const float raw0 = b.trunk_out[s], raw1 = b.trunk_out[n + s];
  if (d_sigma != nullptr && d_sigma[s] != 0.0f) {
    const float dact = p.trunc_exp ? (raw0 < kTruncExpMax ? b.sigma[s] : 0.0f) : Sigmoid(raw0);
    dt[0] += d_sigma[s] * dact;
  }
  if (d_beta != nullptr && d_beta[s] != 0.0f) {
    if (b.beta[s] < p.beta_max) dt[1] += d_beta[s] * Sigmoid(raw1);
  }
  float d_x[kMaxWidth];
  MlpBackward(p.trunk, p.trunk_dropout.scale, trunk_w, b.trunk_hidden, dt, s, n, b.trunk_d, d_x,
              p.trunk.input_dim);
  for (int i = 0; i < p.trunk.input_dim; ++i) b.d_enc[static_cast<int64_t>(i) * n + s] = d_x[i];
}

// The weight gradients of an MLP over the batch: for every layer, GW += Xᵀ·D and gb += Σ_s D,
// with X (the layer's input) and D (its pre-activation gradient) feature-major, as column-major
// BLAS calls: gemm(transa, transb, m, n, k, A, lda, B, ldb, C, ldc) for C += op(A)·op(B) (α = β
// = 1, trans = true for a transposed operand) and gemv_t(m, n, A, lda, x, y) for y += Aᵀx.
// cuda_field.cc passes cuBLAS; cuda_math_test.cc passes plain loops.
template <typename Gemm, typename GemvT>
void AddWeightGradients(const MlpParams& p, const float* input, const float* hidden,
                        const float* d, int64_t n, const float* ones, float* grads, Gemm gemm,
                        GemvT gemv_t) {
  const int H = p.hidden_dim, L = p.num_hidden;
  const int rows = static_cast<int>(n);
  for (int l = 0; l <= L; ++l) {
    const int in = l == 0 ? p.input_dim : H;
    const int out = l == L ? p.output_dim : H;
    const float* x = l == 0 ? input : hidden + static_cast<int64_t>(l - 1) * H * n;
    const float* dl = d + static_cast<int64_t>(l) * H * n;
    // Column-major: D is n × out (ld n), X is n × in (ld n); GWᵀ (out × in, ld out) += Dᵀ·X.
    gemm(true, false, out, in, rows, dl, rows, x, rows, grads + p.w_offset[l], out);
    gemv_t(rows, out, dl, rows, ones, grads + p.b_offset[l]);
  }
}

}  // namespace plantnerf::cuda::math
