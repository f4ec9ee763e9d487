#include "core/field/dual_head_field.h"

#include <algorithm>
#include <cmath>
#include <ctime>

#include "core/field/field_math.h"
#include "core/util/check.h"
#include "core/util/rng.h"
#include "core/util/threads.h"

namespace plantnerf {

using field_math::Parallel;
using field_math::SafeDirection;
using field_math::Sigmoid;
using field_math::Softplus;
using field_math::kTruncExpMax;

namespace {

// CPU time in ms of the calling thread / of the whole process (all threads).
double ThreadCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}
double ProcessCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

}  // namespace

// Activations of the last Forward (whole batch) and per-thread scratch.
struct DualHeadField::Workspace : public FieldWorkspace {
  int64_t n = 0;
  DropoutMasks trunk_masks, color_masks;
  std::vector<float> positions;                    // n×3 (clamped copy)
  std::vector<float> enc;                          // n×E
  std::vector<std::vector<float>> trunk_hidden;    // per hidden layer: n×H
  std::vector<float> trunk_out;                    // n×O
  std::vector<float> color_in;                     // n×C
  std::vector<std::vector<float>> color_hidden;    // per hidden layer: n×Hc
  std::vector<float> rgb;                          // n×3 (sigmoid outputs)
  std::vector<float> sigma, beta;                  // n: the heads (their derivatives reuse them)
  std::vector<float> d_enc;                        // n×E (hash grid backward)
  struct PerThread {
    std::vector<float> trunk_grads, color_grads, scratch;
  };
  std::vector<PerThread> threads;
};

DualHeadField::DualHeadField(const DualHeadConfig& config, uint64_t seed) : config_(config) {
  if (config_.use_hash_grid) {
    hash_grid_ = std::make_unique<HashGridEncoding>(config_.hash_grid, DeriveSeed(seed, 1));
    enc_dim_ = hash_grid_->OutputDim();
  } else {
    freq_pos_ = std::make_unique<FrequencyEncoding>(3, config_.position_frequencies, true);
    enc_dim_ = freq_pos_->OutputDim();
  }
  if (config_.direction_sh) {
    dir_dim_ = 16;
  } else {
    freq_dir_ = std::make_unique<FrequencyEncoding>(3, config_.direction_frequencies, true);
    dir_dim_ = freq_dir_->OutputDim();
  }
  config_.trunk.input_dim = enc_dim_;
  config_.trunk.output_dim = 2 + config_.geo_features;
  geo_begin_ = config_.feed_heads_to_color ? 0 : 2;
  geo_dim_ = config_.trunk.output_dim - geo_begin_;
  config_.color.input_dim = geo_dim_ + dir_dim_;
  config_.color.output_dim = 3;
  config_.color.skip_layers.clear();
  trunk_ = std::make_unique<Mlp>(config_.trunk, config_.dropout, "trunk", DeriveSeed(seed, 2));
  color_ = std::make_unique<Mlp>(config_.color, config_.dropout, "color_mlp", DeriveSeed(seed, 3));
}

DualHeadField::~DualHeadField() = default;

std::unique_ptr<FieldWorkspace> DualHeadField::MakeWorkspace() const {
  return std::make_unique<Workspace>();
}

std::vector<ParameterBlock*> DualHeadField::Parameters() {
  std::vector<ParameterBlock*> blocks;
  if (hash_grid_) blocks.push_back(hash_grid_->table());
  blocks.push_back(trunk_->params());
  blocks.push_back(color_->params());
  return blocks;
}

void DualHeadField::ZeroGrad() {
  if (hash_grid_) hash_grid_->ZeroGrad(pool_);
  std::fill(trunk_->params()->grads.begin(), trunk_->params()->grads.end(), 0.0f);
  std::fill(color_->params()->grads.begin(), color_->params()->grads.end(), 0.0f);
}

void DualHeadField::SetFrequencyAnnealing(float progress) {
  if (hash_grid_) hash_grid_->SetAnnealing(progress, config_.annealing_min_levels);
  if (freq_pos_) freq_pos_->SetAnnealing(progress, config_.annealing_min_levels);
}

void DualHeadField::EncodeChunk(const float* x, int64_t m, float* enc, float* scratch) const {
  if (hash_grid_) {
    hash_grid_->Forward(x, m, enc);
  } else {
    for (int64_t i = 0; i < 3 * m; ++i) scratch[i] = 2.0f * x[i] - 1.0f;
    freq_pos_->Forward(scratch, m, enc);
  }
}

void DualHeadField::TrunkHeads(const float* raw, float* sigma, float* beta) const {
  if (sigma != nullptr) {
    *sigma = config_.density_activation == DensityActivation::kTruncExp
                 ? std::exp(std::min(raw[0], kTruncExpMax))
                 : Softplus(raw[0]);
  }
  if (beta != nullptr) *beta = std::min(config_.beta_min + Softplus(raw[1]), config_.beta_max);
}

void DualHeadField::Forward(const float* positions, const float* directions, int64_t n,
                            const DropoutMode& dropout, FieldOutput* out, FieldWorkspace* base) {
  auto* ws = dynamic_cast<Workspace*>(base);
  THROW_CHECK_MSG(ws != nullptr, "workspace of another field type");
  THROW_CHECK_GE(n, 0);
  out->Resize(n);
  ws->n = n;
  ws->trunk_masks = trunk_->Prepare(dropout);
  ws->color_masks = color_->Prepare(dropout);
  const int E = enc_dim_, H = config_.trunk.hidden_dim, O = config_.trunk.output_dim;
  const int C = config_.color.input_dim, Hc = config_.color.hidden_dim;
  const int nt = config_.trunk.num_hidden_layers, nc = config_.color.num_hidden_layers;
  ws->positions.resize(3 * n);
  ws->enc.resize(n * E);
  ws->trunk_hidden.resize(nt);
  for (auto& h : ws->trunk_hidden) h.resize(n * H);
  ws->trunk_out.resize(n * O);
  ws->color_in.resize(n * C);
  ws->color_hidden.resize(nc);
  for (auto& h : ws->color_hidden) h.resize(n * Hc);
  ws->rgb.resize(3 * n);
  ws->sigma.resize(n);
  ws->beta.resize(n);
  const int threads = pool_ ? pool_->num_threads() : 1;
  if (static_cast<int>(ws->threads.size()) < threads) ws->threads.resize(threads);
  std::vector<double> t_enc(threads, 0.0), t_mlp(threads, 0.0);

  Parallel(pool_, n, [&](int64_t begin, int64_t end, int thread) {
    std::vector<float> scratch(std::max<int64_t>(3, dir_dim_) * kChunk), dir_scratch(3 * kChunk);
    std::vector<float*> th(nt), ch(nc);
    for (int64_t s0 = begin; s0 < end; s0 += kChunk) {
      const int64_t m = std::min(kChunk, end - s0);
      const double a = measure_ ? ThreadCpuMs() : 0.0;
      float* pos = ws->positions.data() + 3 * s0;
      for (int64_t i = 0; i < 3 * m; ++i) {
        const float v = positions[3 * s0 + i];
        pos[i] = v >= 0.0f ? (v <= 1.0f ? v : 1.0f) : 0.0f;  // NaN → 0
      }
      float* enc = ws->enc.data() + s0 * E;
      EncodeChunk(pos, m, enc, scratch.data());
      const double b = measure_ ? ThreadCpuMs() : 0.0;
      for (int l = 0; l < nt; ++l) th[l] = ws->trunk_hidden[l].data() + s0 * H;
      float* tout = ws->trunk_out.data() + s0 * O;
      trunk_->Forward(enc, m, ws->trunk_masks, s0, th.data(), tout);
      // Colour input: [geometry features, direction encoding].
      float* cin = ws->color_in.data() + s0 * C;
      float* dirs = dir_scratch.data();
      for (int64_t r = 0; r < m; ++r) SafeDirection(directions + 3 * (s0 + r), dirs + 3 * r);
      if (config_.direction_sh) {
        SphericalHarmonics16(dirs, m, scratch.data());
      } else {
        freq_dir_->Forward(dirs, m, scratch.data());
      }
      for (int64_t r = 0; r < m; ++r) {
        std::copy_n(tout + r * O + geo_begin_, geo_dim_, cin + r * C);
        std::copy_n(scratch.data() + r * dir_dim_, dir_dim_, cin + r * C + geo_dim_);
      }
      for (int l = 0; l < nc; ++l) ch[l] = ws->color_hidden[l].data() + s0 * Hc;
      float* rgb = ws->rgb.data() + 3 * s0;
      color_->Forward(cin, m, ws->color_masks, s0, ch.data(), rgb);
      for (int64_t r = 0; r < m; ++r) {
        for (int k = 0; k < 3; ++k) {
          // NaN-safe sigmoid (a NaN logit gives 0.5 rather than poisoning the render).
          const float v = rgb[3 * r + k];
          rgb[3 * r + k] = v == v ? Sigmoid(v) : 0.5f;
          out->rgb[3 * (s0 + r) + k] = rgb[3 * r + k];
        }
        TrunkHeads(tout + r * O, &ws->sigma[s0 + r], &ws->beta[s0 + r]);
        out->sigma[s0 + r] = ws->sigma[s0 + r];
        out->beta[s0 + r] = ws->beta[s0 + r];
      }
      if (measure_) {
        const double c = ThreadCpuMs();
        t_enc[thread] += b - a;
        t_mlp[thread] += c - b;
      }
    }
  });
  if (measure_) {
    timings_ = Timings{};
    for (int t = 0; t < threads; ++t) timings_.enc_fwd += t_enc[t], timings_.mlp_fwd += t_mlp[t];
  }
}

void DualHeadField::Backward(const float* d_sigma, const float* d_rgb, const float* d_beta,
                             FieldWorkspace* base) {
  auto* ws = dynamic_cast<Workspace*>(base);
  THROW_CHECK_MSG(ws != nullptr, "workspace of another field type");
  const int64_t n = ws->n;
  const int E = enc_dim_, H = config_.trunk.hidden_dim, O = config_.trunk.output_dim;
  const int C = config_.color.input_dim, Hc = config_.color.hidden_dim;
  const int nt = config_.trunk.num_hidden_layers, nc = config_.color.num_hidden_layers;
  const int threads = pool_ ? pool_->num_threads() : 1;
  if (static_cast<int>(ws->threads.size()) < threads) ws->threads.resize(threads);
  const bool need_d_enc = hash_grid_ != nullptr;
  if (need_d_enc) ws->d_enc.resize(n * E);
  const size_t n_trunk = trunk_->params()->values.size();
  const size_t n_color = color_->params()->values.size();
  const int64_t width = std::max({H, Hc, O, C, 3});
  const float beta_max = config_.beta_max;
  const bool trunc_exp = config_.density_activation == DensityActivation::kTruncExp;
  const float trunk_scale = ws->trunk_masks.scale, color_scale = ws->color_masks.scale;

  const double t0 = measure_ ? ProcessCpuMs() : 0.0;
  Parallel(pool_, n, [&](int64_t begin, int64_t end, int thread) {
    auto& pt = ws->threads[thread];
    pt.trunk_grads.assign(n_trunk, 0.0f);
    pt.color_grads.assign(n_color, 0.0f);
    pt.scratch.resize(2 * kChunk * width + kChunk * (3 + C + O + (need_d_enc ? E : 0)));
    float* mlp_scratch = pt.scratch.data();
    float* d_rgb_raw = mlp_scratch + 2 * kChunk * width;
    float* d_cin = d_rgb_raw + 3 * kChunk;
    float* d_tout = d_cin + C * kChunk;
    float* d_enc_chunk = d_tout + O * kChunk;  // m × E, then scattered level-major
    std::vector<const float*> th(nt), ch(nc);
    for (int64_t s0 = begin; s0 < end; s0 += kChunk) {
      const int64_t m = std::min(kChunk, end - s0);
      const float* rgb = ws->rgb.data() + 3 * s0;
      for (int64_t i = 0; i < 3 * m; ++i) {
        const float g = d_rgb ? d_rgb[3 * s0 + i] : 0.0f;
        d_rgb_raw[i] = g * rgb[i] * (1.0f - rgb[i]);
      }
      for (int l = 0; l < nc; ++l) ch[l] = ws->color_hidden[l].data() + s0 * Hc;
      const float* cin = ws->color_in.data() + s0 * C;
      // Only the geometry columns of the colour input need a gradient (directions are fixed).
      color_->Backward(cin, m, ch.data(), d_rgb_raw, color_scale, pt.color_grads.data(), d_cin,
                       mlp_scratch, geo_dim_);
      const float* tout = ws->trunk_out.data() + s0 * O;
      for (int64_t r = 0; r < m; ++r) {
        float* dt = d_tout + r * O;
        std::fill(dt, dt + O, 0.0f);
        const float* dc = d_cin + r * geo_dim_;
        for (int k = 0; k < geo_dim_; ++k) dt[geo_begin_ + k] += dc[k];
        const float* raw = tout + r * O;
        const int64_t s = s0 + r;
        if (d_sigma != nullptr && d_sigma[s] != 0.0f) {
          // trunc_exp: σ = exp(raw) below the cap is its own derivative.
          const float dact = trunc_exp ? (raw[0] < kTruncExpMax ? ws->sigma[s] : 0.0f)
                                       : Sigmoid(raw[0]);
          dt[0] += d_sigma[s] * dact;
        }
        if (d_beta != nullptr && d_beta[s] != 0.0f) {
          // Zero gradient past the clamp at beta_max (β < beta_max ⇔ the clamp did not act).
          if (ws->beta[s] < beta_max) dt[1] += d_beta[s] * Sigmoid(raw[1]);
        }
      }
      for (int l = 0; l < nt; ++l) th[l] = ws->trunk_hidden[l].data() + s0 * H;
      const float* enc = ws->enc.data() + s0 * E;
      trunk_->Backward(enc, m, th.data(), d_tout, trunk_scale, pt.trunk_grads.data(),
                       need_d_enc ? d_enc_chunk : nullptr, mlp_scratch);
      if (need_d_enc) ToLevelMajor(d_enc_chunk, s0, m, n, ws->d_enc.data());
    }
  });
  const double t1 = measure_ ? ProcessCpuMs() : 0.0;
  // Deterministic reduction: thread 0, 1, … in order.
  float* tg = trunk_->params()->grads.data();
  float* cg = color_->params()->grads.data();
  for (int t = 0; t < threads; ++t) {
    const auto& pt = ws->threads[t];
    if (pt.trunk_grads.size() != n_trunk) continue;  // thread got no work
    for (size_t i = 0; i < n_trunk; ++i) tg[i] += pt.trunk_grads[i];
    for (size_t i = 0; i < n_color; ++i) cg[i] += pt.color_grads[i];
  }
  // Threads that did no work this call must not be summed again next call.
  for (auto& pt : ws->threads) pt.trunk_grads.clear(), pt.color_grads.clear();
  const double t2 = measure_ ? ProcessCpuMs() : 0.0;
  if (need_d_enc)
    hash_grid_->BackwardTable(ws->positions.data(), ws->d_enc.data(), n, pool_,
                              HashGridEncoding::GradLayout::kLevelMajor);
  const double t3 = measure_ ? ProcessCpuMs() : 0.0;
  if (measure_) {
    timings_.mlp_bwd = t1 - t0;
    timings_.reduce = t2 - t1;
    timings_.enc_bwd = t3 - t2;
  }
}

int64_t DualHeadField::WorkspaceBytesPerSample() const {
  // The Workspace's per-sample arrays (positions, encoding, hidden layers, trunk output, colour
  // input, rgb, σ, β, encoding gradient) and the FieldOutput (σ, rgb, β).
  const int64_t floats = 5 + 2 * enc_dim_ +
                         int64_t{config_.trunk.num_hidden_layers} * config_.trunk.hidden_dim +
                         config_.trunk.output_dim + config_.color.input_dim +
                         int64_t{config_.color.num_hidden_layers} * config_.color.hidden_dim + 3 +
                         5;
  return 4 * floats;
}

void DualHeadField::ToLevelMajor(const float* chunk, int64_t s0, int64_t m, int64_t n,
                                 float* d_enc) const {
  const int L = config_.hash_grid.num_levels, F = config_.hash_grid.features_per_level;
  for (int l = 0; l < L; ++l) {
    float* dst = d_enc + (l * n + s0) * F;
    const float* src = chunk + l * F;
    if (F == 2) {
      for (int64_t r = 0; r < m; ++r) {
        dst[2 * r] = src[r * enc_dim_];
        dst[2 * r + 1] = src[r * enc_dim_ + 1];
      }
    } else {
      for (int64_t r = 0; r < m; ++r)
        for (int f = 0; f < F; ++f) dst[r * F + f] = src[r * enc_dim_ + f];
    }
  }
}

void DualHeadField::DensityAndBeta(const float* positions, int64_t n, const DropoutMode& dropout,
                                   float* sigma, float* beta) const {
  const DropoutMasks masks = trunk_->Prepare(dropout);
  const int E = enc_dim_, H = config_.trunk.hidden_dim, O = config_.trunk.output_dim;
  const int nt = config_.trunk.num_hidden_layers;
  Parallel(pool_, n, [&](int64_t begin, int64_t end, int) {
    std::vector<float> pos(3 * kChunk), scratch(3 * kChunk), enc(kChunk * E), tout(kChunk * O);
    std::vector<std::vector<float>> hidden(nt, std::vector<float>(kChunk * H));
    std::vector<float*> th(nt);
    for (int l = 0; l < nt; ++l) th[l] = hidden[l].data();
    for (int64_t s0 = begin; s0 < end; s0 += kChunk) {
      const int64_t m = std::min(kChunk, end - s0);
      for (int64_t i = 0; i < 3 * m; ++i) {
        const float v = positions[3 * s0 + i];
        pos[i] = v >= 0.0f ? (v <= 1.0f ? v : 1.0f) : 0.0f;
      }
      EncodeChunk(pos.data(), m, enc.data(), scratch.data());
      trunk_->Forward(enc.data(), m, masks, s0, th.data(), tout.data());
      for (int64_t r = 0; r < m; ++r)
        TrunkHeads(tout.data() + r * O, sigma ? sigma + s0 + r : nullptr,
                   beta ? beta + s0 + r : nullptr);
    }
  });
}

void DualHeadField::DensityOnly(const float* positions, int64_t n, float* sigma) const {
  DensityAndBeta(positions, n, DropoutMode::Off(), sigma, nullptr);
}

}  // namespace plantnerf
