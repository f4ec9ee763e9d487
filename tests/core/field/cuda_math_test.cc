// The arithmetic of the CUDA kernels (core/field/cuda/field_math.h) run on the CPU, sample by
// sample, against the CPU field: every build runs this, so the kernels' indexing, layouts,
// dropout masks, heads and the weight-gradient GEMM calls (as column-major BLAS calls, the way
// cuBLAS gets them) are checked even where no GPU exists. EmulatedCudaField does what
// cuda::CudaHashGridField does, with host vectors for device buffers and loops for launches.
#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <vector>

#include "core/field/cuda/field_math.h"
#include "core/field/cuda/field_params.h"
#include "core/field/dual_head_field.h"
#include "core/field/field_reference.h"

namespace plantnerf {
namespace {

using cuda::FieldBuffers;
using cuda::FieldParams;

// C (m×n, ld ldc) += op(A)·op(B), column-major (cublasSgemm with α = β = 1).
void HostGemm(bool ta, bool tb, int m, int n, int k, const float* a, int lda, const float* b,
              int ldb, float* c, int ldc) {
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < m; ++i) {
      double sum = 0;
      for (int p = 0; p < k; ++p) {
        const float av = ta ? a[p + int64_t{i} * lda] : a[i + int64_t{p} * lda];
        const float bv = tb ? b[j + int64_t{p} * ldb] : b[p + int64_t{j} * ldb];
        sum += double(av) * bv;
      }
      c[i + int64_t{j} * ldc] += static_cast<float>(sum);
    }
}
// y (n) += Aᵀ·x, A m×n column-major (cublasSgemv CUBLAS_OP_T with α = β = 1).
void HostGemvT(int m, int n, const float* a, int lda, const float* x, float* y) {
  for (int j = 0; j < n; ++j) {
    double sum = 0;
    for (int i = 0; i < m; ++i) sum += double(a[i + int64_t{j} * lda]) * x[i];
    y[j] += static_cast<float>(sum);
  }
}

class EmulatedCudaField : public Field {
 public:
  explicit EmulatedCudaField(std::unique_ptr<DualHeadField> host)
      : host_(std::move(host)), base_(cuda::MakeFieldParams(*host_)) {
    table_grads_.assign(host_->hash_grid()->table()->values.size(), 0.0f);
    trunk_grads_.assign(base_.trunk.num_floats, 0.0f);
    color_grads_.assign(base_.color.num_floats, 0.0f);
    bits_.assign((base_.grid.total_rows + 31) / 32, 0u);
  }
  std::string Type() const override { return host_->Type(); }
  std::unique_ptr<FieldWorkspace> MakeWorkspace() const override {
    return std::make_unique<Workspace>();
  }

  void Forward(const float* positions, const float* directions, int64_t n,
               const DropoutMode& dropout, FieldOutput* out, FieldWorkspace* base) override {
    auto* ws = dynamic_cast<Workspace*>(base);
    ws->Resize(n, base_);
    ws->p = base_;
    cuda::SetPassParams(*host_, dropout, host_->trunk().mask_pool().data(),
                        host_->color_mlp().mask_pool().data(), &ws->p);
    ws->positions.assign(positions, positions + 3 * n);
    ws->directions.assign(directions, directions + 3 * n);
    const FieldBuffers b = ws->Buffers();
    Encode(ws->p, ws->positions.data(), n, b.pos, b.enc);
    for (int64_t s = 0; s < n; ++s)
      cuda::math::ForwardSample(ws->p, b, Trunk(), Color(), s, n, false);
    out->Resize(n);
    std::copy_n(ws->sigma.data(), n, out->sigma.data());
    std::copy_n(ws->out_rgb.data(), 3 * n, out->rgb.data());
    std::copy_n(ws->beta.data(), n, out->beta.data());
  }

  void Backward(const float* d_sigma, const float* d_rgb, const float* d_beta,
                FieldWorkspace* base) override {
    auto* ws = dynamic_cast<Workspace*>(base);
    const int64_t n = ws->n;
    const FieldBuffers b = ws->Buffers();
    for (int64_t s = 0; s < n; ++s)
      cuda::math::BackwardSample(ws->p, b, Trunk(), Color(), s, n, d_sigma, d_rgb, d_beta);
    const std::vector<float> ones(n, 1.0f);
    cuda::math::AddWeightGradients(ws->p.color, b.color_in, b.color_hidden, b.color_d, n,
                                   ones.data(), color_grads_.data(), HostGemm, HostGemvT);
    cuda::math::AddWeightGradients(ws->p.trunk, b.enc, b.trunk_hidden, b.trunk_d, n, ones.data(),
                                   trunk_grads_.data(), HostGemm, HostGemvT);
    for (int l = 0; l < ws->p.grid.num_levels; ++l)
      for (int64_t s = 0; s < n; ++s)
        cuda::math::EncodeBackwardSample(
            ws->p.grid, b.pos, b.d_enc, n, s, l, table_grads_.data(),
            [](float* dst, float v) { *dst += v; },
            [this](uint32_t row) { bits_[row >> 5] |= 1u << (row & 31); });
    // "Download", as CudaHashGridField::DownloadGradients.
    host_->trunk().params()->grads = trunk_grads_;
    host_->color_mlp().params()->grads = color_grads_;
    ParameterBlock* table = host_->hash_grid()->table();
    table->touched_rows.clear();
    for (size_t w = 0; w < bits_.size(); ++w)
      for (int k = 0; k < 32; ++k)
        if ((bits_[w] >> k) & 1u) table->touched_rows.push_back(static_cast<uint32_t>(w * 32 + k));
    const int F = table->row_size;
    for (uint32_t row : table->touched_rows)
      std::copy_n(table_grads_.data() + size_t{row} * F, F, table->grads.data() + size_t{row} * F);
  }

  void DensityOnly(const float* positions, int64_t n, float* sigma) const override {
    DensityAndBeta(positions, n, DropoutMode::Off(), sigma, nullptr);
  }
  void DensityAndBeta(const float* positions, int64_t n, const DropoutMode& dropout, float* sigma,
                      float* beta) const override {
    FieldParams p = base_;
    cuda::SetPassParams(*host_, dropout, host_->trunk().mask_pool().data(),
                        host_->color_mlp().mask_pool().data(), &p);
    std::vector<float> pos(3 * n), enc(size_t(p.trunk.input_dim) * n), s_out(n), b_out(n);
    Encode(p, positions, n, pos.data(), enc.data());
    FieldBuffers b;
    b.enc = enc.data();
    b.sigma = s_out.data();
    b.beta = b_out.data();
    for (int64_t s = 0; s < n; ++s) cuda::math::ForwardSample(p, b, Trunk(), nullptr, s, n, true);
    if (sigma) std::copy(s_out.begin(), s_out.end(), sigma);
    if (beta) std::copy(b_out.begin(), b_out.end(), beta);
  }
  std::vector<ParameterBlock*> Parameters() override { return host_->Parameters(); }
  void ZeroGrad() override {
    host_->ZeroGrad();
    std::fill(table_grads_.begin(), table_grads_.end(), 0.0f);
    std::fill(trunk_grads_.begin(), trunk_grads_.end(), 0.0f);
    std::fill(color_grads_.begin(), color_grads_.end(), 0.0f);
    std::fill(bits_.begin(), bits_.end(), 0u);
  }
  Json Config() const override { return host_->Config(); }
  float DropoutProbability() const override { return host_->DropoutProbability(); }
  void SetFrequencyAnnealing(float progress) override { host_->SetFrequencyAnnealing(progress); }
  void SetThreadPool(ThreadPool*) override {}

 private:
  struct Workspace : public FieldWorkspace {
    int64_t n = 0;
    FieldParams p;
    std::vector<float> positions, directions, pos, enc, trunk_hidden, trunk_out, color_in,
        color_hidden, rgb_act, sigma, beta, out_rgb, trunk_d, color_d, d_enc;
    void Resize(int64_t count, const FieldParams& q) {
      n = count;
      const size_t m = count;
      const size_t H = q.trunk.hidden_dim, Hc = q.color.hidden_dim, O = q.trunk.output_dim;
      pos.assign(3 * m, 0.0f);
      enc.assign(size_t(q.trunk.input_dim) * m, 0.0f);
      trunk_hidden.assign(q.trunk.num_hidden * H * m, 0.0f);
      trunk_out.assign(O * m, 0.0f);
      color_in.assign(size_t(q.color.input_dim) * m, 0.0f);
      color_hidden.assign(q.color.num_hidden * Hc * m, 0.0f);
      rgb_act.assign(3 * m, 0.0f);
      sigma.assign(m, 0.0f);
      beta.assign(m, 0.0f);
      out_rgb.assign(3 * m, 0.0f);
      trunk_d.assign((q.trunk.num_hidden * H + O) * m, 0.0f);
      color_d.assign((q.color.num_hidden * Hc + 3) * m, 0.0f);
      d_enc.assign(size_t(q.trunk.input_dim) * m, 0.0f);
    }
    FieldBuffers Buffers() {
      FieldBuffers b;
      b.positions = positions.data();
      b.directions = directions.data();
      b.pos = pos.data();
      b.enc = enc.data();
      b.trunk_hidden = trunk_hidden.data();
      b.trunk_out = trunk_out.data();
      b.color_in = color_in.data();
      b.color_hidden = color_hidden.data();
      b.rgb_act = rgb_act.data();
      b.sigma = sigma.data();
      b.beta = beta.data();
      b.out_rgb = out_rgb.data();
      b.trunk_d = trunk_d.data();
      b.color_d = color_d.data();
      b.d_enc = d_enc.data();
      return b;
    }
  };
  const float* Trunk() const { return host_->trunk().params()->values.data(); }
  const float* Color() const { return host_->color_mlp().params()->values.data(); }
  // LaunchEncode: the clamp, then every (sample, level).
  void Encode(const FieldParams& p, const float* positions, int64_t n, float* pos,
              float* enc) const {
    for (int64_t i = 0; i < 3 * n; ++i) pos[i] = cuda::math::ClampUnit(positions[i]);
    const float* table = host_->hash_grid()->table()->values.data();
    for (int l = 0; l < p.grid.num_levels; ++l)
      for (int64_t s = 0; s < n; ++s) cuda::math::EncodeSample(p.grid, table, pos, n, s, l, enc);
  }

  std::unique_ptr<DualHeadField> host_;
  FieldParams base_;
  std::vector<float> table_grads_, trunk_grads_, color_grads_;
  std::vector<uint32_t> bits_;
};

Json KernelConfig(int trunk_layers, const char* activation) {
  return Json{{"otype", "HashGridField"},
              {"encoding",
               {{"n_levels", 8},
                {"log2_hashmap_size", 12},
                {"base_resolution", 4},
                {"max_resolution", 256},
                {"init_scale", 0.3}}},
              {"trunk", {{"n_neurons", 64}, {"n_hidden_layers", trunk_layers}}},
              {"color_mlp", {{"n_neurons", 64}, {"n_hidden_layers", 2}}},
              {"density_activation", activation},
              {"dropout", 0.1}};
}

void ExpectKernelsMatchCpu(const Json& config) {
  FieldReference cpu = MakeFieldReferenceInputs(config, 5, 1024);
  FieldReference emulated = cpu;
  DualHeadField cpu_field(DualHeadConfig::FromJson(config), cpu.seed);
  RunFieldReference(cpu_field, &cpu);
  EmulatedCudaField kernels(
      std::make_unique<DualHeadField>(DualHeadConfig::FromJson(config), cpu.seed));
  RunFieldReference(kernels, &emulated);
  for (const auto& d : CompareFieldReferences(cpu, emulated)) {
    EXPECT_LE(d.relative, 1e-5) << d.name << ": max |diff| " << d.max_abs_diff << " of "
                                << d.max_abs_ref;
  }
}

TEST(CudaKernelMath, FastShapeMatchesCpuField) { ExpectKernelsMatchCpu(KernelConfig(1, "trunc_exp")); }

TEST(CudaKernelMath, BalancedShapeSoftplusMatchesCpuField) {
  ExpectKernelsMatchCpu(KernelConfig(2, "softplus"));
}

TEST(CudaKernelMath, FitsOnlyTheHashGridField) {
  std::string why;
  EXPECT_TRUE(cuda::FitsKernels(DualHeadField(DualHeadConfig::FromJson(KernelConfig(1, "trunc_exp")), 1), &why));
  EXPECT_FALSE(cuda::FitsKernels(DualHeadField(DualHeadConfig::Defaults("NerfMlpField"), 1), &why));
  EXPECT_NE(why.find("hash-grid"), std::string::npos) << why;
  Json wide = KernelConfig(1, "trunc_exp");
  wide["trunk"]["n_neurons"] = 128;
  EXPECT_FALSE(cuda::FitsKernels(DualHeadField(DualHeadConfig::FromJson(wide), 1), &why));
  EXPECT_NE(why.find("64"), std::string::npos) << why;
}

}  // namespace
}  // namespace plantnerf
