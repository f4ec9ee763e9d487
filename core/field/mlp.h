// A fully connected ReLU network with dropout after every hidden layer, processed in chunks of
// samples with row-major batched GEMMs (Eigen::Map on contiguous buffers, float32).
//
// Layer l maps in_l → out_l: Y = X·W_l + b_l (W_l stored in_l × out_l row-major). Hidden layers
// apply ReLU then dropout (H = ReLU(Y)·m/(1−p), m ∈ {0,1}); the last layer is linear. A skip layer
// takes [H_{l−1}, network input] as its input (NeRF's skip at layer 4).
//
// Dropout masks: per-sample masks come from a fixed pool of bit masks (drawn once from the
// network's seed); sample i of a pass with seed s uses pool entry Hash(s, i, layer) — cheap,
// reproducible and independent of threads. A fixed-pass mask is drawn exactly from the pass seed
// (Bernoulli(1−p) per unit) and shared by every sample of the pass.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/field/field.h"

namespace plantnerf {

// Architecture of an Mlp.
struct MlpShape {
  int input_dim = 32;
  int hidden_dim = 64;
  int num_hidden_layers = 1;  // ≥ 0 (0: a single linear layer)
  int output_dim = 16;
  std::vector<int> skip_layers;  // hidden layer indices (≥ 1) whose input also gets the network input
};

// Dropout masks of one pass for one Mlp (see the file comment). Build with Prepare().
struct DropoutMasks {
  DropoutMode mode;
  float scale = 1.0f;   // 1/(1−p) in dropout passes, 1 when off
  int words = 0;        // 64-bit words per mask
  std::vector<uint64_t> fixed;  // kFixedPass: one mask per hidden layer (layers × words)
};

// The network. Parameters are one ParameterBlock: for each layer W_l then b_l.
class Mlp {
 public:
  // Pool size of per-sample dropout masks per layer.
  static constexpr int kMaskPoolSize = 4096;

  // He-uniform init for hidden layers, Xavier-uniform for the output layer, zero biases.
  Mlp(const MlpShape& shape, float dropout_p, const std::string& name, uint64_t seed);

  // The architecture.
  const MlpShape& shape() const { return shape_; }
  // Dropout probability.
  float dropout_p() const { return p_; }
  // Parameters (weights and biases of every layer).
  ParameterBlock* params() { return &params_; }
  // Read-only parameters.
  const ParameterBlock& params() const { return params_; }
  // Number of layers (hidden + output).
  int NumLayers() const { return static_cast<int>(layer_in_.size()); }
  // True when this network runs on the AVX-512 small-matrix kernels (core/field/mlp_kernels.h:
  // every layer ≤ 64 wide, no skip layers, kernels compiled in and enabled); else Eigen.
  bool UsesFusedKernels() const;

  // Process-wide switch for the small-matrix kernels (default on; benchmarks compare both
  // paths in one run). Results of the two paths agree to float rounding, not bit for bit.
  static void SetFusedKernelsEnabled(bool enabled);
  static bool FusedKernelsEnabled();

  // The per-sample mask pool: per hidden layer kMaskPoolSize masks of (hidden_dim + 63) / 64
  // words (empty without dropout). Sample i of a per-sample pass with seed s at layer l uses entry
  // Mix64(Mix64(s ^ 0x51ed27·(l+1)) + i) mod kMaskPoolSize (the CUDA field draws the same masks).
  const std::vector<uint64_t>& mask_pool() const { return mask_pool_; }

  // Masks of a pass (a pass with p = 0 or mode Off has no dropout).
  DropoutMasks Prepare(const DropoutMode& mode) const;

  // Forward of m samples: x (m × input_dim); hidden[l] (m × hidden_dim) receives H_l for each
  // hidden layer (kept for backward); y (m × output_dim). `first_sample` is the global index of
  // sample 0 (selects the per-sample masks).
  void Forward(const float* x, int64_t m, const DropoutMasks& masks, int64_t first_sample,
               float* const* hidden, float* y) const;

  // Backward of the same m samples: accumulates dL/dparams into grads (params().values layout),
  // writes dL/dx into d_x when non-null: m × d_x_cols, the gradient of the first d_x_cols input
  // columns (−1: all input_dim; fewer only without skip layers). d_y is m × output_dim.
  // `scratch` needs 2·m·max(hidden_dim, output_dim) floats. `scale` is masks.scale of the forward.
  void Backward(const float* x, int64_t m, const float* const* hidden, const float* d_y,
                float scale, float* grads, float* d_x, float* scratch, int d_x_cols = -1) const;

 private:
  void ApplyHidden(int layer, float* y, int64_t m, const DropoutMasks& masks,
                   int64_t first_sample) const;
  // The dropout mask words of sample `sample` at hidden layer `layer` (masks not kOff).
  const uint64_t* RowMask(int layer, const DropoutMasks& masks, int64_t sample) const;

  MlpShape shape_;
  float p_ = 0.0f;
  std::vector<int> layer_in_, layer_out_;
  std::vector<size_t> w_offset_, b_offset_;
  std::vector<bool> layer_skip_;
  ParameterBlock params_;
  std::vector<uint64_t> mask_pool_;  // per hidden layer: kMaskPoolSize × words
  int mask_words_ = 0;
  uint64_t pool_seed_ = 0;
  bool fusable_ = false;  // shape fits the small-matrix kernels
};

}  // namespace plantnerf
