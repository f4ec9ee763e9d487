// Host-side launchers of the CUDA kernels of the hash-grid field (implemented in *.cu). Plain
// C++: no CUDA header is needed to include this file. Every pointer in a *Buffers struct is a
// device pointer; launches go to the default stream and return without waiting.
//
// Device layouts: per-sample inputs and outputs (positions, directions, σ, rgb, β and their
// gradients) are sample-major as on the CPU (n×3, n); activations kept for the backward are
// feature-major (feature j of sample s at j·n + s), so that a warp's loads and stores coalesce.
//
// The kernels follow the CPU field (core/field/dual_head_field.cc, encoding.cc, mlp.cc) operation
// by operation, with the same dropout masks (the same 64-bit mask pool and hash), so their results
// agree with the CPU to float rounding (tests/core/field/cuda_field_test.cc).
#pragma once

#include <cstdint>
#include <string>

namespace plantnerf::cuda {

constexpr int kMaxLevels = 32;   // hash-grid levels
constexpr int kMaxWidth = 64;    // widest layer input or output of the fused MLP kernels
constexpr int kMaxHidden = 8;    // hidden layers per MLP
constexpr int kMaskPoolSize = 4096;  // = Mlp::kMaskPoolSize

// The hash grid's level geometry and the current annealing weights.
struct HashGridParams {
  int num_levels = 0;                  // L
  int features = 2;                    // F (1, 2, 4 or 8)
  int resolution[kMaxLevels] = {};     // cells per axis
  uint32_t offset[kMaxLevels] = {};    // first table row of the level
  uint32_t size[kMaxLevels] = {};      // rows of the level (a power of two when hashed)
  int dense[kMaxLevels] = {};          // 1: dense indexing
  float weight[kMaxLevels] = {};       // annealing weight (0: level off)
  uint32_t total_rows = 0;             // rows of the whole table
};

// One MLP's shape and where each layer's W (in × out, row-major) and b live in its block.
struct MlpParams {
  int input_dim = 0, hidden_dim = 0, num_hidden = 0, output_dim = 0;
  int w_offset[kMaxHidden + 1] = {};
  int b_offset[kMaxHidden + 1] = {};
  int num_floats = 0;
};

// Dropout of one MLP in one pass (core/field/mlp.h DropoutMasks).
struct DropoutParams {
  int kind = 0;                          // 0 off, 1 per sample (mask pool), 2 fixed pass
  uint64_t seed = 0;                     // per-sample: the step seed
  float scale = 1.0f;                    // 1/(1−p), 1 when off
  uint64_t fixed[kMaxHidden] = {};       // fixed pass: the mask word of each hidden layer
  const uint64_t* pool = nullptr;        // device: num_hidden × kMaskPoolSize words
};

// Everything the fused field kernels need besides buffers.
struct FieldParams {
  HashGridParams grid;
  MlpParams trunk, color;
  DropoutParams trunk_dropout, color_dropout;
  int geo_begin = 0, geo_dim = 0;  // trunk outputs [geo_begin, geo_begin+geo_dim) feed colour
  int trunc_exp = 1;               // density activation: 1 trunc_exp, 0 softplus
  float beta_min = 1e-3f, beta_max = 0.25f;
};

// Device buffers of one forward (and the backward after it) over n samples.
struct FieldBuffers {
  const float* table = nullptr;    // hash table values (rows × F)
  const float* trunk_w = nullptr;  // trunk parameter block
  const float* color_w = nullptr;  // colour MLP parameter block
  const float* positions = nullptr;   // n×3 input (unclamped)
  const float* directions = nullptr;  // n×3 input
  float* pos = nullptr;            // n×3 clamped positions (for the encoding backward)
  float* enc = nullptr;            // E×n
  float* trunk_hidden = nullptr;   // num_hidden × H × n
  float* trunk_out = nullptr;      // O×n raw trunk outputs
  float* color_in = nullptr;       // C×n
  float* color_hidden = nullptr;   // num_hidden × Hc × n
  float* rgb_act = nullptr;        // 3×n sigmoid outputs
  float* sigma = nullptr;          // n
  float* beta = nullptr;           // n
  float* out_rgb = nullptr;        // n×3 (sample-major output)
  // Backward.
  float* trunk_d = nullptr;        // (num_hidden·H + O) × n: dL/d(pre-activation) per layer
  float* color_d = nullptr;        // (num_hidden·Hc + 3) × n
  float* d_enc = nullptr;          // E×n
};

// True when the kernels of this binary can run on the current device (built for its
// architecture); otherwise false with the CUDA error in `why`.
bool ProbeKernels(std::string* why);

// Clamps positions into [0,1]^3 (NaN → 0) into buffers.pos and writes the encoding buffers.enc.
void LaunchEncode(const HashGridParams& grid, const float* table, const float* positions,
                  int64_t n, float* pos, float* enc);

// The fused trunk + heads (+ SH directions + colour MLP unless trunk_only): reads buffers.enc,
// writes the activations, σ, β and (unless trunk_only) rgb. Returns false when the shape does not
// fit the fused kernels (every width ≤ kMaxWidth, ≤ kMaxHidden hidden layers).
bool LaunchFieldForward(const FieldParams& params, const FieldBuffers& buffers, int64_t n,
                        bool trunk_only);

// The fused backward of the MLPs and heads: from dL/dσ, dL/drgb, dL/dβ (sample-major; any may be
// null) writes the per-layer pre-activation gradients (trunk_d, color_d) and d_enc.
void LaunchFieldBackward(const FieldParams& params, const FieldBuffers& buffers, int64_t n,
                         const float* d_sigma, const float* d_rgb, const float* d_beta);

// Hash-table gradient: adds lw·w_k·d_enc to the 8 corner rows of every sample and level
// (atomics) and sets each touched row's bit in `touched_bits` (one bit per row).
void LaunchEncodeBackward(const HashGridParams& grid, const float* pos, const float* d_enc,
                          int64_t n, float* table_grads, uint32_t* touched_bits);

// grads[i] = values[rows[i]·F + f] gathers (compact ← table), for downloading touched rows.
void LaunchGatherRows(const float* table, const uint32_t* rows, int64_t count, int row_size,
                      float* compact);

// Adam for one block on the device (core/train/adam.h ElementUpdate, same float operations).
struct AdamParams {
  float beta1 = 0.9f, beta2 = 0.99f, one_minus_beta1 = 0.1f, one_minus_beta2 = 0.01f;
  float step_size = 0.0f;   // lr / (1 − β1^t)
  float inv_bias2 = 1.0f;   // 1 / (1 − β2^t)
  float epsilon = 1e-15f;
  float l2 = 0.0f;          // λ for L2 decay, else 0
  float decoupled = 0.0f;   // lr·λ for decoupled decay, else 0
};
// Dense: every element of the block.
void LaunchAdamDense(const AdamParams& adam, float* values, const float* grads, float* m,
                     float* v, int64_t size);
// Sparse (lazy): only rows whose bit is set in `touched_bits` (rows × row_size floats).
void LaunchAdamSparse(const AdamParams& adam, float* values, const float* grads, float* m,
                      float* v, const uint32_t* touched_bits, int64_t rows, int row_size);

// Volume compositing of packed rays (core/volume/compositing.h, colour only): ray r owns samples
// [ray_begin[r], ray_begin[r+1]) with σ (n), rgb (n×3) and interval lengths dt (n = t_end −
// t_start). Forward writes the colour over `background` (3 floats, device), the opacity (rays)
// and the weights w_i (n). Backward turns dL/dcolour (rays×3) into dL/dσ (n) and dL/drgb (n×3).
void LaunchCompositeForward(const int64_t* ray_begin, int64_t rays, const float* sigma,
                            const float* rgb, const float* dt, const float* background,
                            float* color, float* opacity, float* weights);
void LaunchCompositeBackward(const int64_t* ray_begin, int64_t rays, const float* sigma,
                             const float* rgb, const float* dt, const float* background,
                             const float* opacity, const float* weights, const float* d_color,
                             float* d_sigma, float* d_rgb);

}  // namespace plantnerf::cuda
