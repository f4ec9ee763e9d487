// The dual-head MC-Dropout field behind both presets:
//
//   position x ∈ [0,1]^3 ─ encoding ─► trunk MLP ─► [raw σ, raw β, geometry features]
//   [geometry features, direction encoding] ─► colour MLP ─► sigmoid ─► c(x, d)
//   σ = trunc_exp(raw σ) or softplus(raw σ);  β(x) = min(β_min + softplus(raw β), β_max)
//
// "otype": "HashGridField" (fast / balanced): hash-grid encoding, trunk 1×64 → 16 outputs (raw σ,
//   raw β and 14 features; like instant-ngp all 16 feed the colour MLP), SH degree-4 directions,
//   colour MLP 2×64 → 3.
// "otype": "NerfMlpField" (paper): frequency encoding L=10 of 2x−1, trunk 8×256 with a skip into
//   layer 4 (0-based hidden layer 5 gets [h, γ(x)], as NeRF's skips=[4]), outputs raw σ, raw β and
//   a 256-feature layer; directions by frequency encoding L=4; colour MLP 1×128 → 3.
// Dropout p (default 0.1) after every hidden layer of both MLPs. Coarse+fine hierarchical
// sampling uses two NerfMlpFields (set "dropout": 0 on the coarse one if wanted).
//
// Config keys (all optional; defaults by otype; Config() echoes the resolved values):
//   "encoding": hash grid: {"n_levels","n_features_per_level","log2_hashmap_size",
//               "base_resolution","max_resolution","init_scale"}; frequency: {"n_frequencies"}
//   "direction_encoding": {"otype": "SphericalHarmonics"} | {"otype": "Frequency","n_frequencies"}
//   "trunk": {"n_neurons","n_hidden_layers","skip_layers":[…],"n_geo_features"}
//   "color_mlp": {"n_neurons","n_hidden_layers"}
//   "feed_heads_to_color": bool (raw σ and raw β also feed the colour MLP)
//   "dropout": p ∈ [0, 0.9];  "beta_min" > 0;  "beta_max" ∈ (beta_min, 0.25]
//   "density_activation": "trunc_exp" | "softplus";  "annealing_min_levels" (levels / bands on at
//   progress 0)
#pragma once

#include <memory>
#include <string>

#include "core/field/encoding.h"
#include "core/field/field.h"
#include "core/field/field_math.h"
#include "core/field/mlp.h"

namespace plantnerf {

// Density activation of the trunk's first output.
enum class DensityActivation { kTruncExp, kSoftplus };

// The resolved configuration of a DualHeadField.
struct DualHeadConfig {
  std::string otype = "HashGridField";
  bool use_hash_grid = true;
  HashGridOptions hash_grid;
  int position_frequencies = 10;   // NerfMlpField
  bool direction_sh = true;        // else frequency encoding
  int direction_frequencies = 4;
  MlpShape trunk;                  // input/output dims filled in by the field
  int geo_features = 14;
  MlpShape color;
  bool feed_heads_to_color = true;
  float dropout = 0.1f;
  float beta_min = 1e-3f;
  float beta_max = 0.25f;
  DensityActivation density_activation = DensityActivation::kTruncExp;
  int annealing_min_levels = 4;

  // Defaults for an otype ("HashGridField" or "NerfMlpField"); UserError otherwise.
  static DualHeadConfig Defaults(const std::string& otype);
  // Parses (defaults from "otype"); bad values throw UserError naming the key.
  static DualHeadConfig FromJson(const Json& j);
  // The resolved JSON.
  Json ToJson() const;
};

// See the file comment.
class DualHeadField : public Field {
 public:
  // Samples per chunk processed by one thread at a time (fits L2 for the fast preset).
  static constexpr int64_t kChunk = field_math::kChunk;

  // Builds and initialises the field from a resolved config.
  DualHeadField(const DualHeadConfig& config, uint64_t seed);
  ~DualHeadField() override;

  std::string Type() const override { return config_.otype; }
  std::unique_ptr<FieldWorkspace> MakeWorkspace() const override;
  void Forward(const float* positions_in_unit_box, const float* directions, int64_t n,
               const DropoutMode& dropout, FieldOutput* out, FieldWorkspace* ws) override;
  void Backward(const float* d_sigma, const float* d_rgb, const float* d_beta,
                FieldWorkspace* ws) override;
  void DensityOnly(const float* positions_in_unit_box, int64_t n, float* sigma) const override;
  void DensityAndBeta(const float* positions_in_unit_box, int64_t n, const DropoutMode& dropout,
                      float* sigma, float* beta) const override;
  std::vector<ParameterBlock*> Parameters() override;
  void ZeroGrad() override;
  Json Config() const override { return config_.ToJson(); }
  float DropoutProbability() const override { return config_.dropout; }
  void SetFrequencyAnnealing(float progress) override;
  void SetThreadPool(ThreadPool* pool) override { pool_ = pool; }
  int64_t WorkspaceBytesPerSample() const override;
  std::unique_ptr<MultiPassEvaluator> MakeMultiPassEvaluator(ThreadPool* pool) override;

  // The encodings and networks (tests and benchmarks look inside).
  const DualHeadConfig& config() const { return config_; }
  HashGridEncoding* hash_grid() { return hash_grid_.get(); }
  FrequencyEncoding* position_encoding() { return freq_pos_.get(); }
  Mlp& trunk() { return *trunk_; }
  Mlp& color_mlp() { return *color_; }
  // Floats per sample of the position encoding.
  int EncodingDim() const { return enc_dim_; }

  // Per-kernel CPU time of the last Forward/Backward in ms, summed over threads (benchmark
  // breakdown; CPU time is robust to other load on the machine): encoding forward, MLPs forward
  // (with heads), MLPs backward, gradient reduction, encoding backward.
  struct Timings {
    double enc_fwd = 0, mlp_fwd = 0, mlp_bwd = 0, enc_bwd = 0, reduce = 0;
  };
  // Timings of the last calls (only measured when `measure` was enabled).
  const Timings& timings() const { return timings_; }
  // Enables the per-kernel timers (adds a few clock reads per chunk).
  void SetMeasureTimings(bool measure) { measure_ = measure; }

 private:
  friend class DualHeadMultiPass;
  struct Workspace;
  void EncodeChunk(const float* x, int64_t m, float* enc, float* scratch) const;
  void TrunkHeads(const float* raw, float* sigma, float* beta) const;
  // Copies samples [s0, s0+m) of an m × E encoding gradient into the level-major d_enc of an
  // n-sample batch (HashGridEncoding::GradLayout::kLevelMajor).
  void ToLevelMajor(const float* chunk, int64_t s0, int64_t m, int64_t n, float* d_enc) const;

  DualHeadConfig config_;
  std::unique_ptr<HashGridEncoding> hash_grid_;
  std::unique_ptr<FrequencyEncoding> freq_pos_;
  std::unique_ptr<FrequencyEncoding> freq_dir_;
  std::unique_ptr<Mlp> trunk_;
  std::unique_ptr<Mlp> color_;
  int enc_dim_ = 0;
  int dir_dim_ = 0;
  int geo_begin_ = 0;
  int geo_dim_ = 0;
  ThreadPool* pool_ = nullptr;
  bool measure_ = false;
  Timings timings_;
};

}  // namespace plantnerf
