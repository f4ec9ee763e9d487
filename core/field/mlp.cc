#include "core/field/mlp.h"

#include <Eigen/Core>

#include <algorithm>
#include <atomic>
#include <cmath>

#include "core/field/mlp_kernels.h"
#include "core/util/check.h"
#include "core/util/rng.h"

namespace plantnerf {

namespace {

using RowMat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using RowVec = Eigen::Matrix<float, 1, Eigen::Dynamic>;

inline uint64_t Mix64(uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

void DrawMask(Rng* rng, float p, int width, uint64_t* words) {
  const int n_words = (width + 63) / 64;
  for (int w = 0; w < n_words; ++w) words[w] = 0;
  for (int j = 0; j < width; ++j)
    if (rng->UniformDouble() >= p) words[j >> 6] |= uint64_t{1} << (j & 63);
}

std::atomic<bool> g_fused_kernels{true};

// W (in × out, row-major) transposed: the first `rows` input rows → out × rows.
void Transpose(const float* w, int in, int out, int rows, float* wt) {
  for (int i = 0; i < rows; ++i)
    for (int o = 0; o < out; ++o) wt[o * rows + i] = w[i * out + o];
  (void)in;
}

}  // namespace

void Mlp::SetFusedKernelsEnabled(bool enabled) { g_fused_kernels = enabled; }
bool Mlp::FusedKernelsEnabled() { return g_fused_kernels; }
bool Mlp::UsesFusedKernels() const { return fusable_ && g_fused_kernels.load(std::memory_order_relaxed); }

Mlp::Mlp(const MlpShape& shape, float dropout_p, const std::string& name, uint64_t seed)
    : shape_(shape), p_(dropout_p) {
  THROW_CHECK_GT(shape.input_dim, 0);
  THROW_CHECK_GT(shape.output_dim, 0);
  THROW_CHECK_GE(shape.num_hidden_layers, 0);
  THROW_CHECK(dropout_p >= 0.0f && dropout_p < 1.0f);
  const int H = shape.num_hidden_layers;
  size_t offset = 0;
  for (int l = 0; l <= H; ++l) {
    const bool skip = std::find(shape.skip_layers.begin(), shape.skip_layers.end(), l) !=
                      shape.skip_layers.end();
    THROW_CHECK(!skip || (l >= 1 && l < H));
    const int in = (l == 0 ? shape.input_dim : shape.hidden_dim) + (skip ? shape.input_dim : 0);
    const int out = l == H ? shape.output_dim : shape.hidden_dim;
    layer_in_.push_back(in);
    layer_out_.push_back(out);
    layer_skip_.push_back(skip);
    w_offset_.push_back(offset);
    offset += static_cast<size_t>(in) * out;
    b_offset_.push_back(offset);
    offset += out;
  }
  params_.name = name;
  params_.values.assign(offset, 0.0f);
  params_.grads.assign(offset, 0.0f);
  Rng rng(seed, 3);
  for (int l = 0; l <= H; ++l) {
    const int in = layer_in_[l], out = layer_out_[l];
    const float bound = l < H ? std::sqrt(6.0f / in) : std::sqrt(6.0f / (in + out));
    float* w = params_.values.data() + w_offset_[l];
    for (size_t i = 0; i < static_cast<size_t>(in) * out; ++i)
      w[i] = (2.0f * rng.Uniform() - 1.0f) * bound;
  }
  fusable_ = mlp_kernels::Available() && shape.skip_layers.empty();
  for (size_t l = 0; l < layer_in_.size(); ++l)
    fusable_ = fusable_ && layer_in_[l] <= 64 && layer_out_[l] <= 64;
  mask_words_ = (shape.hidden_dim + 63) / 64;
  pool_seed_ = rng.NextU64();
  if (p_ > 0.0f && H > 0) {
    mask_pool_.resize(static_cast<size_t>(H) * kMaskPoolSize * mask_words_);
    Rng mask_rng(pool_seed_, 5);
    for (size_t i = 0; i < static_cast<size_t>(H) * kMaskPoolSize; ++i)
      DrawMask(&mask_rng, p_, shape.hidden_dim, mask_pool_.data() + i * mask_words_);
  }
}

DropoutMasks Mlp::Prepare(const DropoutMode& mode) const {
  DropoutMasks masks;
  masks.words = mask_words_;
  if (p_ == 0.0f || mode.kind == DropoutMode::Kind::kOff || shape_.num_hidden_layers == 0) {
    masks.mode = DropoutMode::Off();
    return masks;
  }
  masks.mode = mode;
  masks.scale = 1.0f / (1.0f - p_);
  if (mode.kind == DropoutMode::Kind::kFixedPass) {
    const int H = shape_.num_hidden_layers;
    masks.fixed.resize(static_cast<size_t>(H) * mask_words_);
    for (int l = 0; l < H; ++l) {
      Rng rng(DeriveSeed(mode.seed, static_cast<uint64_t>(l)), pool_seed_);
      DrawMask(&rng, p_, shape_.hidden_dim, masks.fixed.data() + l * mask_words_);
    }
  }
  return masks;
}

const uint64_t* Mlp::RowMask(int layer, const DropoutMasks& masks, int64_t sample) const {
  const int words = masks.words;
  if (masks.mode.kind == DropoutMode::Kind::kFixedPass)
    return masks.fixed.data() + static_cast<size_t>(layer) * words;
  const uint64_t* pool = mask_pool_.data() + static_cast<size_t>(layer) * kMaskPoolSize * words;
  const uint64_t salt = Mix64(masks.mode.seed ^ (0x51ed27ull * (layer + 1)));
  const uint64_t h = Mix64(salt + static_cast<uint64_t>(sample));
  return pool + (h & (kMaskPoolSize - 1)) * words;
}

void Mlp::ApplyHidden(int layer, float* y, int64_t m, const DropoutMasks& masks,
                      int64_t first_sample) const {
  const int out = layer_out_[layer];
  const float* b = params_.values.data() + b_offset_[layer];
  const auto kind = masks.mode.kind;
  if (kind == DropoutMode::Kind::kOff) {
    for (int64_t r = 0; r < m; ++r) {
      float* row = y + r * out;
      for (int j = 0; j < out; ++j) row[j] = std::max(row[j] + b[j], 0.0f);
    }
    return;
  }
  const float scale = masks.scale;
  const int words = masks.words;
  for (int64_t r = 0; r < m; ++r) {
    const uint64_t* bits = RowMask(layer, masks, first_sample + r);
    float* row = y + r * out;
    for (int w = 0; w < words; ++w) {
      const uint64_t word = bits[w];
      const int j0 = w * 64, j1 = std::min(out, j0 + 64);
      for (int j = j0; j < j1; ++j) {
        const float keep = static_cast<float>((word >> (j - j0)) & 1u) * scale;
        row[j] = std::max(row[j] + b[j], 0.0f) * keep;
      }
    }
  }
}

void Mlp::Forward(const float* x, int64_t m, const DropoutMasks& masks, int64_t first_sample,
                  float* const* hidden, float* y) const {
  const int H = shape_.num_hidden_layers;
  const float* values = params_.values.data();
  const bool fused = UsesFusedKernels();
  std::vector<const uint64_t*> row_masks;
  for (int l = 0; l <= H; ++l) {
    const int in = layer_in_[l], out = layer_out_[l];
    float* dst = l == H ? y : hidden[l];
    if (fused) {
      const float* src = l == 0 ? x : hidden[l - 1];
      if (l < H) {
        // Bias, ReLU and dropout fused into the product's store (same bits as ApplyHidden).
        mlp_kernels::HiddenEpilogue ep;
        ep.bias = values + b_offset_[l];
        if (masks.mode.kind != DropoutMode::Kind::kOff) {
          row_masks.resize(static_cast<size_t>(m));
          for (int64_t r = 0; r < m; ++r) row_masks[r] = RowMask(l, masks, first_sample + r);
          ep.row_bits = row_masks.data();
          ep.scale = masks.scale;
        }
        mlp_kernels::MatMulHidden(src, m, in, values + w_offset_[l], out, ep, dst);
      } else {
        mlp_kernels::MatMul(src, m, in, values + w_offset_[l], out, dst);
        const float* b = values + b_offset_[l];
        for (int64_t r = 0; r < m; ++r)
          for (int j = 0; j < out; ++j) dst[r * out + j] += b[j];
      }
      continue;
    }
    Eigen::Map<RowMat> Y(dst, m, out);
    Eigen::Map<const RowMat> W(values + w_offset_[l], in, out);
    if (l == 0) {
      Y.noalias() = Eigen::Map<const RowMat>(x, m, in) * W;
    } else {
      const int hin = shape_.hidden_dim;
      Eigen::Map<const RowMat> X(hidden[l - 1], m, hin);
      if (layer_skip_[l]) {
        Y.noalias() = X * W.topRows(hin);
        Y.noalias() += Eigen::Map<const RowMat>(x, m, shape_.input_dim) *
                       W.bottomRows(shape_.input_dim);
      } else {
        Y.noalias() = X * W;
      }
    }
    if (l < H) {
      ApplyHidden(l, dst, m, masks, first_sample);
    } else {
      const float* b = values + b_offset_[l];
      for (int64_t r = 0; r < m; ++r)
        for (int j = 0; j < out; ++j) dst[r * out + j] += b[j];
    }
  }
}

void Mlp::Backward(const float* x, int64_t m, const float* const* hidden, const float* d_y,
                   float scale, float* grads, float* d_x, float* scratch, int d_x_cols) const {
  const int H = shape_.num_hidden_layers;
  const int hin = shape_.hidden_dim;
  const int xin = shape_.input_dim;
  const int dxc = d_x_cols < 0 ? xin : d_x_cols;
  THROW_CHECK(dxc <= xin && (dxc == xin || shape_.skip_layers.empty()));
  const float* values = params_.values.data();
  const int64_t width = std::max(shape_.hidden_dim, shape_.output_dim);
  float* buf_a = scratch;
  float* buf_b = scratch + m * width;
  const bool fused = UsesFusedKernels();
  if (d_x != nullptr && dxc == xin && !fused) std::fill(d_x, d_x + m * xin, 0.0f);
  // `d` holds dL/d(pre-activation) of layer l.
  const float* d = d_y;
  for (int l = H; l >= 0; --l) {
    const int in = layer_in_[l], out = layer_out_[l];
    float* dpre = (l == H) ? nullptr : buf_a;
    if (l < H) {
      // dL/dY_l = dL/dH_l ⊙ [H_l > 0]·scale (H > 0 ⇔ ReLU active and unit kept); on the fused
      // path the product that wrote dL/dH_l applied it already.
      const float* h = hidden[l];
      if (!fused)
        for (int64_t i = 0; i < m * out; ++i) dpre[i] = h[i] > 0.0f ? dpre[i] * scale : 0.0f;
      d = dpre;
    }
    Eigen::Map<const RowMat> D(d, m, out);
    Eigen::Map<RowMat> GW(grads + w_offset_[l], in, out);
    Eigen::Map<const RowMat> W(values + w_offset_[l], in, out);
    // Bias gradient: explicit row loop (Eigen's reductions peel by address alignment, which
    // would make the summation order, and so the bits, depend on where buffers landed).
    {
      float* gb = grads + b_offset_[l];
      for (int64_t r = 0; r < m; ++r) {
        const float* dr = d + r * out;
        for (int j = 0; j < out; ++j) gb[j] += dr[j];
      }
    }
    if (fused) {
      // Small-matrix kernels: GW += Xᵀ D, dX = D Wᵀ (no skip layers on this path).
      const float* X = l == 0 ? x : hidden[l - 1];
      mlp_kernels::AddTransposedProduct(X, m, in, d, out, grads + w_offset_[l]);
      float wt[64 * 64];
      if (l == 0) {
        if (d_x != nullptr) {
          Transpose(values + w_offset_[l], in, out, dxc, wt);
          mlp_kernels::MatMul(d, m, out, wt, dxc, d_x);
        }
      } else {
        float* next = (d == buf_a) ? buf_b : buf_a;
        Transpose(values + w_offset_[l], in, out, hin, wt);
        mlp_kernels::HiddenEpilogue gate;  // dL/dH_{l−1} → dL/dY_{l−1}
        gate.gate = hidden[l - 1];
        gate.scale = scale;
        mlp_kernels::MatMulHidden(d, m, out, wt, hin, gate, next);
        if (next != buf_a) std::swap(buf_a, buf_b);
      }
      continue;
    }
    if (l == 0) {
      Eigen::Map<const RowMat> X(x, m, xin);
      GW.noalias() += X.transpose() * D;
      if (d_x != nullptr && dxc == xin) {
        Eigen::Map<RowMat>(d_x, m, xin).noalias() += D * W.transpose();
      } else if (d_x != nullptr) {
        Eigen::Map<RowMat>(d_x, m, dxc).noalias() = D * W.topRows(dxc).transpose();
      }
    } else {
      Eigen::Map<const RowMat> X(hidden[l - 1], m, hin);
      // dL/dH_{l−1} goes to the other buffer, which becomes dpre of layer l−1.
      float* next = (d == buf_a) ? buf_b : buf_a;
      Eigen::Map<RowMat> DH(next, m, hin);
      if (layer_skip_[l]) {
        Eigen::Map<const RowMat> XI(x, m, xin);
        GW.topRows(hin).noalias() += X.transpose() * D;
        GW.bottomRows(xin).noalias() += XI.transpose() * D;
        DH.noalias() = D * W.topRows(hin).transpose();
        if (d_x != nullptr)
          Eigen::Map<RowMat>(d_x, m, xin).noalias() += D * W.bottomRows(xin).transpose();
      } else {
        GW.noalias() += X.transpose() * D;
        DH.noalias() = D * W.transpose();
      }
      // Swap so that buf_a is always the buffer holding dL/dH_{l−1}.
      if (next != buf_a) std::swap(buf_a, buf_b);
    }
  }
}

}  // namespace plantnerf
