// CUDA kernels of the hash-grid field: encoding forward/backward and the fused MLP + heads
// forward/backward (see kernels.h). One thread per sample (per sample and level for the
// encoding); the weights of both MLPs sit in shared memory and every thread of a block reads the
// same weight at the same time (a broadcast); activations a thread needs for the next layer stay
// in its registers / local memory. Weight gradients are GEMMs over the batch (cuda_field.cc,
// cuBLAS), as tiny-cuda-nn's fully fused MLP does for its weight gradients. The per-sample
// arithmetic is in field_math.h (shared with the host-side test of the kernels).
#include <cuda_runtime.h>

#include <cstdint>

#include "core/field/cuda/field_math.h"
#include "core/field/cuda/kernels.h"

namespace plantnerf::cuda {
namespace {

constexpr int kThreads = 128;

__global__ void ClampKernel(const float* __restrict__ in, int64_t count, float* __restrict__ out) {
  const int64_t i = blockIdx.x * int64_t{blockDim.x} + threadIdx.x;
  if (i < count) out[i] = math::ClampUnit(in[i]);
}

// blockIdx.y = level.
__global__ void EncodeKernel(HashGridParams grid, const float* __restrict__ table,
                             const float* __restrict__ pos, int64_t n, float* __restrict__ enc) {
  const int64_t s = blockIdx.x * int64_t{blockDim.x} + threadIdx.x;
  if (s < n) math::EncodeSample(grid, table, pos, n, s, blockIdx.y, enc);
}

__global__ void EncodeBackwardKernel(HashGridParams grid, const float* __restrict__ pos,
                                     const float* __restrict__ d_enc, int64_t n,
                                     float* __restrict__ grads, uint32_t* __restrict__ bits) {
  const int64_t s = blockIdx.x * int64_t{blockDim.x} + threadIdx.x;
  if (s >= n) return;
  math::EncodeBackwardSample(
      grid, pos, d_enc, n, s, blockIdx.y, grads, [](float* dst, float v) { atomicAdd(dst, v); },
      [bits](uint32_t row) { atomicOr(bits + (row >> 5), 1u << (row & 31)); });
}

__global__ void GatherRowsKernel(const float* __restrict__ table, const uint32_t* __restrict__ rows,
                                 int64_t count, int row_size, float* __restrict__ compact) {
  const int64_t i = blockIdx.x * int64_t{blockDim.x} + threadIdx.x;
  if (i >= count * row_size) return;
  const int64_t r = i / row_size;
  const int f = static_cast<int>(i - r * row_size);
  compact[i] = table[static_cast<int64_t>(rows[r]) * row_size + f];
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
  if (s < n) math::ForwardSample(p, b, trunk_w, color_w, s, n, trunk_only != 0);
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
  if (s < n) math::BackwardSample(p, b, trunk_w, color_w, s, n, d_sigma, d_rgb, d_beta);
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
