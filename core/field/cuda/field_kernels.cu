// CUDA kernels of the hash-grid field: encoding forward/backward and the fused MLP + heads
// forward/backward (see kernels.h). One thread per sample (per sample and level for the
// encoding); the weights of both MLPs sit in shared memory and every thread of a block reads the
// same weight at the same time (a broadcast); activations a thread needs for the next layer stay
// in its registers / local memory. Weight gradients are GEMMs over the batch (cuda_field.cc,
// cuBLAS), as tiny-cuda-nn's fully fused MLP does for its weight gradients.
#include <cuda_runtime.h>

#include <cstdint>

#include "core/field/cuda/kernels.h"

namespace plantnerf::cuda {
namespace {

constexpr int kThreads = 128;
constexpr float kTruncExpMax = 15.0f;

__device__ inline float ClampUnit(float v) { return v >= 0.0f ? (v <= 1.0f ? v : 1.0f) : 0.0f; }
__device__ inline float Softplus(float x) { return x > 20.0f ? x : log1pf(expf(x)); }
__device__ inline float Sigmoid(float x) { return 1.0f / (1.0f + expf(-x)); }

// core/field/mlp.cc Mix64.
__device__ inline uint64_t Mix64(uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// The dropout mask word of `sample` at hidden layer `layer` (Mlp::RowMask with one word).
__device__ inline uint64_t MaskWord(const DropoutParams& d, int layer, int64_t sample) {
  if (d.kind == 2) return d.fixed[layer];
  const uint64_t salt = Mix64(d.seed ^ (0x51ed27ull * static_cast<uint64_t>(layer + 1)));
  const uint64_t h = Mix64(salt + static_cast<uint64_t>(sample));
  return d.pool[static_cast<int64_t>(layer) * kMaskPoolSize + (h & (kMaskPoolSize - 1))];
}

// Corner c of the cell of x at one level: row (relative to the level) and trilinear weight.
struct Cell {
  uint32_t c[3];
  float f[3];
};

__device__ inline Cell MakeCell(const float* x, int res) {
  Cell cell;
  for (int a = 0; a < 3; ++a) {
    const float p = __fmul_rn(ClampUnit(x[a]), static_cast<float>(res));
    int i = static_cast<int>(p);
    i = i < res ? i : res - 1;
    cell.c[a] = static_cast<uint32_t>(i);
    cell.f[a] = __fsub_rn(p, static_cast<float>(i));
  }
  return cell;
}

__device__ inline void Corner(const Cell& cell, int corner, int res, bool dense, uint32_t size,
                              uint32_t* index, float* weight) {
  const uint32_t ox = corner & 1, oy = (corner >> 1) & 1, oz = (corner >> 2) & 1;
  const uint32_t ix = cell.c[0] + ox, iy = cell.c[1] + oy, iz = cell.c[2] + oz;
  const uint32_t stride = static_cast<uint32_t>(res) + 1;
  *index = dense ? ix + stride * (iy + stride * iz)
                 : (ix ^ (iy * 2654435761u) ^ (iz * 805459861u)) & (size - 1);
  const float wx = ox ? cell.f[0] : 1.0f - cell.f[0];
  const float wy = oy ? cell.f[1] : 1.0f - cell.f[1];
  const float wz = oz ? cell.f[2] : 1.0f - cell.f[2];
  *weight = __fmul_rn(__fmul_rn(wx, wy), wz);
}

__global__ void ClampKernel(const float* __restrict__ in, int64_t count, float* __restrict__ out) {
  const int64_t i = blockIdx.x * int64_t{blockDim.x} + threadIdx.x;
  if (i < count) out[i] = ClampUnit(in[i]);
}

// blockIdx.y = level.
__global__ void EncodeKernel(HashGridParams grid, const float* __restrict__ table,
                             const float* __restrict__ pos, int64_t n, float* __restrict__ enc) {
  const int64_t s = blockIdx.x * int64_t{blockDim.x} + threadIdx.x;
  const int l = blockIdx.y;
  if (s >= n) return;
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
#pragma unroll
      for (int f = 0; f < 8; ++f)
        if (f < F) acc[f] += w * __ldg(e + f);
    }
  }
#pragma unroll
  for (int f = 0; f < 8; ++f)
    if (f < F) enc[static_cast<int64_t>(l * F + f) * n + s] = lw * acc[f];
}

__global__ void EncodeBackwardKernel(HashGridParams grid, const float* __restrict__ pos,
                                     const float* __restrict__ d_enc, int64_t n,
                                     float* __restrict__ grads, uint32_t* __restrict__ bits) {
  const int64_t s = blockIdx.x * int64_t{blockDim.x} + threadIdx.x;
  const int l = blockIdx.y;
  if (s >= n) return;
  const int F = grid.features;
  const float lw = grid.weight[l];
  if (lw == 0.0f) return;
  float g[8];
  bool any = false;
#pragma unroll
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
#pragma unroll
    for (int f = 0; f < 8; ++f)
      if (f < F) atomicAdd(grads + static_cast<int64_t>(row) * F + f, lw_w * g[f]);
    atomicOr(bits + (row >> 5), 1u << (row & 31));
  }
}

__global__ void GatherRowsKernel(const float* __restrict__ table, const uint32_t* __restrict__ rows,
                                 int64_t count, int row_size, float* __restrict__ compact) {
  const int64_t i = blockIdx.x * int64_t{blockDim.x} + threadIdx.x;
  if (i >= count * row_size) return;
  const int64_t r = i / row_size;
  const int f = static_cast<int>(i - r * row_size);
  compact[i] = table[static_cast<int64_t>(rows[r]) * row_size + f];
}

// y[0, out) = x[0, in) · W + b, W (in × out row-major) and b in shared memory.
__device__ inline void Dense(const float* x, int in, const float* __restrict__ w,
                             const float* __restrict__ b, int out, float* y) {
  float acc[kMaxWidth];
#pragma unroll
  for (int j = 0; j < kMaxWidth; ++j) acc[j] = 0.0f;
  for (int i = 0; i < in; ++i) {
    const float xi = x[i];
    const float* wi = w + i * out;
#pragma unroll
    for (int j = 0; j < kMaxWidth; ++j)
      if (j < out) acc[j] = fmaf(xi, wi[j], acc[j]);
  }
#pragma unroll
  for (int j = 0; j < kMaxWidth; ++j)
    if (j < out) y[j] = acc[j] + b[j];
}

// ReLU, then dropout (bit j of `word` keeps unit j, times scale) when `masked`.
__device__ inline void ReluDropout(float* y, int out, bool masked, uint64_t word, float scale) {
#pragma unroll
  for (int j = 0; j < kMaxWidth; ++j) {
    if (j >= out) break;
    float v = fmaxf(y[j], 0.0f);
    if (y[j] != y[j]) v = y[j];  // std::max(NaN, 0) keeps the NaN
    if (masked) v *= static_cast<float>((word >> j) & 1u) * scale;
    y[j] = v;
  }
}

// Runs one MLP's hidden layers and output layer on x (in registers/local memory), storing each
// hidden layer's output feature-major at hidden + l·H·n; the output goes to y.
__device__ inline void MlpForward(const MlpParams& p, const DropoutParams& d, const float* weights,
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

__device__ inline void SafeDirection(const float* d, float* out) {
  const double n2 = double(d[0]) * d[0] + double(d[1]) * d[1] + double(d[2]) * d[2];
  if (!(n2 > 1e-30 && n2 < 1e300)) {
    out[0] = out[1] = 0.0f;
    out[2] = 1.0f;
    return;
  }
  const double inv = 1.0 / sqrt(n2);
  for (int a = 0; a < 3; ++a) out[a] = static_cast<float>(d[a] * inv);
}

__device__ inline void SphericalHarmonics16(const float* dir, float* o) {
  const float x = dir[0], y = dir[1], z = dir[2];
  const float xy = x * y, xz = x * z, yz = y * z, x2 = x * x, y2 = y * y, z2 = z * z;
  o[0] = 0.28209479177387814f;
  o[1] = -0.48860251190291987f * y;
  o[2] = 0.48860251190291987f * z;
  o[3] = -0.48860251190291987f * x;
  o[4] = 1.0925484305920792f * xy;
  o[5] = -1.0925484305920792f * yz;
  o[6] = 0.94617469575755997f * z2 - 0.31539156525251999f;
  o[7] = -1.0925484305920792f * xz;
  o[8] = 0.54627421529603959f * x2 - 0.54627421529603959f * y2;
  o[9] = 0.59004358992664352f * y * (-3.0f * x2 + y2);
  o[10] = 2.8906114426405538f * xy * z;
  o[11] = 0.45704579946446572f * y * (1.0f - 5.0f * z2);
  o[12] = 0.3731763325901154f * z * (5.0f * z2 - 3.0f);
  o[13] = 0.45704579946446572f * x * (1.0f - 5.0f * z2);
  o[14] = 1.4453057213202769f * z * (x2 - y2);
  o[15] = 0.59004358992664352f * x * (-x2 + 3.0f * y2);
}

// Copies `count` floats from global to shared memory with the whole block.
__device__ inline void LoadShared(const float* __restrict__ src, int count, float* dst) {
  for (int i = threadIdx.x; i < count; i += blockDim.x) dst[i] = src[i];
}

__global__ void FieldForwardKernel(FieldParams p, FieldBuffers b, int64_t n, int trunk_only) {
  extern __shared__ float shared[];
  float* trunk_w = shared;
  float* color_w = shared + p.trunk.num_floats;
  LoadShared(b.trunk_w, p.trunk.num_floats, trunk_w);
  if (!trunk_only) LoadShared(b.color_w, p.color.num_floats, color_w);
  __syncthreads();
  const int64_t s = blockIdx.x * int64_t{blockDim.x} + threadIdx.x;
  if (s >= n) return;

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

  // Colour input: [geometry features, SH of the direction].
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

// Back-propagates the pre-activation gradient `d` (out_dim floats, the output layer's) through an
// MLP: stores every layer's pre-activation gradient feature-major (d_store + offset of layer l;
// hidden layers first, l·H·n, then the output layer at num_hidden·H·n), and writes dL/dx of the
// first `dx_cols` inputs into dx.
__device__ inline void MlpBackward(const MlpParams& p, float scale, const float* weights,
                                   const float* hidden, float* d, int64_t s, int64_t n,
                                   float* d_store, float* dx, int dx_cols) {
  const int H = p.hidden_dim, L = p.num_hidden;
  {
    float* store = d_store + static_cast<int64_t>(L) * H * n;
    for (int j = 0; j < p.output_dim; ++j) store[j * n + s] = d[j];
  }
  float next[kMaxWidth];
  int out = p.output_dim;
  for (int l = L; l >= 0; --l) {
    const float* w = weights + p.w_offset[l];
    const int rows = l == 0 ? dx_cols : H;  // inputs whose gradient is needed
    float* dst = l == 0 ? dx : next;
    for (int i = 0; i < rows; ++i) {
      const float* wi = w + i * out;
      float acc = 0.0f;
#pragma unroll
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

__global__ void FieldBackwardKernel(FieldParams p, FieldBuffers b, int64_t n,
                                    const float* __restrict__ d_sigma,
                                    const float* __restrict__ d_rgb,
                                    const float* __restrict__ d_beta) {
  extern __shared__ float shared[];
  float* trunk_w = shared;
  float* color_w = shared + p.trunk.num_floats;
  LoadShared(b.trunk_w, p.trunk.num_floats, trunk_w);
  LoadShared(b.color_w, p.color.num_floats, color_w);
  __syncthreads();
  const int64_t s = blockIdx.x * int64_t{blockDim.x} + threadIdx.x;
  if (s >= n) return;

  // Colour: through the sigmoid, then the colour MLP (gradient of the geometry columns only).
  float d[kMaxWidth];
  for (int k = 0; k < 3; ++k) {
    const float c = b.rgb_act[static_cast<int64_t>(k) * n + s];
    const float g = d_rgb != nullptr ? d_rgb[3 * s + k] : 0.0f;
    d[k] = g * c * (1.0f - c);
  }
  float d_geo[kMaxWidth];
  MlpBackward(p.color, p.color_dropout.scale, color_w, b.color_hidden, d, s, n, b.color_d, d_geo,
              p.geo_dim);
  // Trunk outputs: geometry features plus the heads.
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

bool Fits(const MlpParams& p) {
  return p.input_dim <= kMaxWidth && p.hidden_dim <= kMaxWidth && p.output_dim <= kMaxWidth &&
         p.num_hidden >= 0 && p.num_hidden <= kMaxHidden;
}

int Blocks(int64_t n) { return static_cast<int>((n + kThreads - 1) / kThreads); }

size_t SharedBytes(const FieldParams& p, bool trunk_only) {
  return sizeof(float) * (p.trunk.num_floats + (trunk_only ? 0 : p.color.num_floats));
}

}  // namespace

bool ProbeKernels(std::string* why) {
  cudaFuncAttributes attributes;
  const cudaError_t error = cudaFuncGetAttributes(&attributes, ClampKernel);
  if (error == cudaSuccess) return true;
  if (why) *why = cudaGetErrorString(error);
  cudaGetLastError();  // clear the sticky error
  return false;
}

void LaunchEncode(const HashGridParams& grid, const float* table, const float* positions,
                  int64_t n, float* pos, float* enc) {
  if (n <= 0) return;
  ClampKernel<<<Blocks(3 * n), kThreads>>>(positions, 3 * n, pos);
  EncodeKernel<<<dim3(Blocks(n), grid.num_levels), kThreads>>>(grid, table, pos, n, enc);
}

bool LaunchFieldForward(const FieldParams& params, const FieldBuffers& buffers, int64_t n,
                        bool trunk_only) {
  if (!Fits(params.trunk) || !Fits(params.color)) return false;
  if (n <= 0) return true;
  const size_t shared = SharedBytes(params, trunk_only);
  cudaFuncSetAttribute(FieldForwardKernel, cudaFuncAttributeMaxDynamicSharedMemorySize,
                       static_cast<int>(shared));
  FieldForwardKernel<<<Blocks(n), kThreads, shared>>>(params, buffers, n, trunk_only ? 1 : 0);
  return true;
}

void LaunchFieldBackward(const FieldParams& params, const FieldBuffers& buffers, int64_t n,
                         const float* d_sigma, const float* d_rgb, const float* d_beta) {
  if (n <= 0) return;
  const size_t shared = SharedBytes(params, false);
  cudaFuncSetAttribute(FieldBackwardKernel, cudaFuncAttributeMaxDynamicSharedMemorySize,
                       static_cast<int>(shared));
  FieldBackwardKernel<<<Blocks(n), kThreads, shared>>>(params, buffers, n, d_sigma, d_rgb,
                                                       d_beta);
}

void LaunchEncodeBackward(const HashGridParams& grid, const float* pos, const float* d_enc,
                          int64_t n, float* table_grads, uint32_t* touched_bits) {
  if (n <= 0) return;
  EncodeBackwardKernel<<<dim3(Blocks(n), grid.num_levels), kThreads>>>(grid, pos, d_enc, n,
                                                                       table_grads, touched_bits);
}

void LaunchGatherRows(const float* table, const uint32_t* rows, int64_t count, int row_size,
                      float* compact) {
  if (count <= 0) return;
  GatherRowsKernel<<<Blocks(count * row_size), kThreads>>>(table, rows, count, row_size, compact);
}

}  // namespace plantnerf::cuda
