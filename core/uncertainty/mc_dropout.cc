#include "core/uncertainty/mc_dropout.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>

#include <fmt/format.h>

#include "core/field/dual_head_field.h"
#include "core/field/encoding.h"
#include "core/field/mlp.h"
#include "core/util/check.h"
#include "core/util/rng.h"
#include "core/util/threads.h"
#include "core/volume/compositing.h"
#include "core/volume/sampling.h"

namespace plantnerf::uncertainty {

bool McDropoutOptions::IsValid(std::string* error) const {
  if (passes < 2 || passes > 10000) {
    if (error) {
      *error = fmt::format(
          "MC-Dropout needs at least 2 passes (U_ep divides by K − 1) and at most 10000 (got K = {})",
          passes);
    }
    return false;
  }
  if (tile_rays < 1 || tile_rays > (int64_t{1} << 22)) {
    if (error) *error = fmt::format("tile_rays must lie in [1, 4194304] (got {})", tile_rays);
    return false;
  }
  return true;
}

Json McDropoutOptions::ToJson() const {
  return Json{{"passes", passes},
              {"seed", seed},
              {"tile_rays", tile_rays},
              {"share_encoding", share_encoding}};
}

void UncertaintyRays::Resize(int64_t n) {
  rgb.resize(3 * n);
  u_al.resize(n);
  u_ep.resize(n);
  u_total.resize(n);
  depth.resize(n);
  opacity.resize(n);
}

Json McDropoutSummary::ToJson() const {
  return Json{{"passes", passes},   {"dropout_p", dropout_p},
              {"rays", rays},       {"samples_per_pass", samples},
              {"shared_encoding", shared_encoding}, {"seconds", seconds},
              {"message", message}};
}

bool CanShareEncoding(const train::ModelView& model) {
  return model.field != nullptr && !model.sampling.Hierarchical() &&
         dynamic_cast<DualHeadField*>(model.field) != nullptr;
}

namespace {

// Per-ray running statistics over the passes (double precision, Welford for the colour).
struct Accumulator {
  std::vector<double> mean_rgb;  // n×3
  std::vector<double> m2;        // n: Σ_k ‖ĉ_k − ĉ‖² (running, summed over channels)
  std::vector<double> u_al, depth, opacity;  // n: running sums
  int count = 0;

  void Reset(int64_t n) {
    mean_rgb.assign(3 * n, 0.0);
    m2.assign(n, 0.0);
    u_al.assign(n, 0.0);
    depth.assign(n, 0.0);
    opacity.assign(n, 0.0);
    count = 0;
  }
  // Adds one pass (rgb n×3, others n). depth already in world units.
  void Add(const float* rgb, const float* ual, const float* dep, const float* opa, int64_t n) {
    ++count;
    const double inv = 1.0 / count;
    for (int64_t r = 0; r < n; ++r) {
      double m2_add = 0.0;
      for (int c = 0; c < 3; ++c) {
        const double x = rgb[3 * r + c];
        double& mean = mean_rgb[3 * r + c];
        const double delta = x - mean;
        mean += delta * inv;
        m2_add += delta * (x - mean);
      }
      m2[r] += m2_add;
      u_al[r] += ual[r];
      depth[r] += dep[r];
      opacity[r] += opa[r];
    }
  }
  // Writes rays [begin, begin + n) of `out`.
  void Finish(int64_t begin, int64_t n, UncertaintyRays* out) const {
    const double inv_k = 1.0 / count;
    const double inv_k1 = 1.0 / (count - 1);
    for (int64_t r = 0; r < n; ++r) {
      const int64_t o = begin + r;
      for (int c = 0; c < 3; ++c) out->rgb[3 * o + c] = static_cast<float>(mean_rgb[3 * r + c]);
      const float ep = static_cast<float>(std::max(0.0, m2[r] * inv_k1));
      const float al = static_cast<float>(u_al[r] * inv_k);
      out->u_ep[o] = ep;
      out->u_al[o] = al;
      out->u_total[o] = ep + al;
      out->depth[o] = static_cast<float>(depth[r] * inv_k);
      out->opacity[o] = static_cast<float>(opacity[r] * inv_k);
    }
  }
};

inline float Softplus(float x) { return x > 20.0f ? x : std::log1p(std::exp(x)); }
inline float Sigmoid(float x) { return 1.0f / (1.0f + std::exp(-x)); }
constexpr float kTruncExpMax = 15.0f;  // DualHeadField's trunc_exp clamp

// Unit direction, or +z for zero / non-finite input (as DualHeadField does).
inline void SafeDirection(const float* d, float* out) {
  const double n2 = double(d[0]) * d[0] + double(d[1]) * d[1] + double(d[2]) * d[2];
  if (!(n2 > 1e-30 && n2 < 1e300)) {
    out[0] = out[1] = 0.0f;
    out[2] = 1.0f;
    return;
  }
  const double inv = 1.0 / std::sqrt(n2);
  for (int a = 0; a < 3; ++a) out[a] = static_cast<float>(d[a] * inv);
}

// Runs fn(chunk_begin, chunk_end, thread) over whole chunks of kChunk samples of [0, n).
void ParallelChunks(ThreadPool* pool, int64_t n,
                    const std::function<void(int64_t, int64_t, int)>& fn) {
  constexpr int64_t kChunk = DualHeadField::kChunk;
  const int64_t chunks = (n + kChunk - 1) / kChunk;
  if (chunks == 0) return;
  if (pool == nullptr || pool->num_threads() == 1 || chunks < 2) {
    fn(0, n, 0);
    return;
  }
  pool->ParallelFor(0, chunks, [&](int64_t cb, int64_t ce, int thread) {
    fn(cb * kChunk, std::min(n, ce * kChunk), thread);
  });
}

// The shared-encoding renderer of a DualHeadField (see the header comment).
class SharedEncodingRenderer {
 public:
  SharedEncodingRenderer(const train::ModelView& model, ThreadPool* pool)
      : model_(model), field_(dynamic_cast<DualHeadField*>(model.field)), pool_(pool) {
    THROW_CHECK(field_ != nullptr);
    const DualHeadConfig& cfg = field_->config();
    enc_dim_ = field_->EncodingDim();
    if (!cfg.direction_sh) {
      dir_freq_ = std::make_unique<FrequencyEncoding>(3, cfg.direction_frequencies, true);
      dir_dim_ = dir_freq_->OutputDim();
    } else {
      dir_dim_ = 16;
    }
    out_dim_ = cfg.trunk.output_dim;
    geo_begin_ = cfg.feed_heads_to_color ? 0 : 2;
    geo_dim_ = out_dim_ - geo_begin_;
    color_in_ = cfg.color.input_dim;
    THROW_CHECK_EQ(color_in_, geo_dim_ + dir_dim_);
    threads_ = pool_ ? pool_->num_threads() : 1;
    scratch_.resize(threads_);
  }

  // Marches and encodes a tile of m rays (once for all passes).
  int64_t PrepareTile(const float* o, const float* d, int64_t m) {
    train::SamplingOptions sampling = model_.sampling;
    MarchOptions march = sampling.march;
    march.jitter = false;
    MarchRays(o, d, m, model_.box, model_.grid, march, 0, &samples_, pool_);
    const int64_t ns = samples_.NumSamples();
    enc_.resize(ns * enc_dim_);
    dir_enc_.resize(ns * dir_dim_);
    ParallelChunks(pool_, ns, [&](int64_t begin, int64_t end, int thread) {
      constexpr int64_t kChunk = DualHeadField::kChunk;
      std::vector<float>& pos = scratch_[thread].pos;
      std::vector<float>& dirs = scratch_[thread].dirs;
      pos.resize(3 * kChunk);
      dirs.resize(3 * kChunk);
      for (int64_t s0 = begin; s0 < end; s0 += kChunk) {
        const int64_t c = std::min(kChunk, end - s0);
        for (int64_t i = 0; i < 3 * c; ++i) {
          const float v = samples_.positions[3 * s0 + i];
          pos[i] = v >= 0.0f ? (v <= 1.0f ? v : 1.0f) : 0.0f;  // NaN → 0, as the field
        }
        float* enc = enc_.data() + s0 * enc_dim_;
        if (field_->hash_grid() != nullptr) {
          field_->hash_grid()->Forward(pos.data(), c, enc);
        } else {
          for (int64_t i = 0; i < 3 * c; ++i) pos[i] = 2.0f * pos[i] - 1.0f;
          field_->position_encoding()->Forward(pos.data(), c, enc);
        }
        for (int64_t r = 0; r < c; ++r) {
          SafeDirection(samples_.directions.data() + 3 * (s0 + r), dirs.data() + 3 * r);
        }
        float* de = dir_enc_.data() + s0 * dir_dim_;
        if (dir_freq_) {
          dir_freq_->Forward(dirs.data(), c, de);
        } else {
          SphericalHarmonics16(dirs.data(), c, de);
        }
      }
    });
    return ns;
  }

  // One pass over the prepared tile: MLPs with the pass's masks, then compositing.
  void RunPass(const DropoutMode& mode, RayOutput* ray_out) {
    const DualHeadConfig& cfg = field_->config();
    const DropoutMasks trunk_masks = field_->trunk().Prepare(mode);
    const DropoutMasks color_masks = field_->color_mlp().Prepare(mode);
    const int64_t ns = samples_.NumSamples();
    out_.Resize(ns);
    const int nt = cfg.trunk.num_hidden_layers, nc = cfg.color.num_hidden_layers;
    const int H = cfg.trunk.hidden_dim, Hc = cfg.color.hidden_dim;
    const bool trunc_exp = cfg.density_activation == DensityActivation::kTruncExp;
    ParallelChunks(pool_, ns, [&](int64_t begin, int64_t end, int thread) {
      constexpr int64_t kChunk = DualHeadField::kChunk;
      Scratch& s = scratch_[thread];
      s.trunk_hidden.resize(nt);
      s.color_hidden.resize(nc);
      std::vector<float*> th(nt), ch(nc);
      for (int l = 0; l < nt; ++l) s.trunk_hidden[l].resize(kChunk * H), th[l] = s.trunk_hidden[l].data();
      for (int l = 0; l < nc; ++l) s.color_hidden[l].resize(kChunk * Hc), ch[l] = s.color_hidden[l].data();
      s.tout.resize(kChunk * out_dim_);
      s.cin.resize(kChunk * color_in_);
      s.rgb.resize(kChunk * 3);
      for (int64_t s0 = begin; s0 < end; s0 += kChunk) {
        const int64_t c = std::min(kChunk, end - s0);
        field_->trunk().Forward(enc_.data() + s0 * enc_dim_, c, trunk_masks, s0, th.data(),
                                s.tout.data());
        for (int64_t r = 0; r < c; ++r) {
          std::copy_n(s.tout.data() + r * out_dim_ + geo_begin_, geo_dim_,
                      s.cin.data() + r * color_in_);
          std::copy_n(dir_enc_.data() + (s0 + r) * dir_dim_, dir_dim_,
                      s.cin.data() + r * color_in_ + geo_dim_);
        }
        field_->color_mlp().Forward(s.cin.data(), c, color_masks, s0, ch.data(), s.rgb.data());
        for (int64_t r = 0; r < c; ++r) {
          for (int k = 0; k < 3; ++k) {
            const float v = s.rgb[3 * r + k];
            out_.rgb[3 * (s0 + r) + k] = v == v ? Sigmoid(v) : 0.5f;
          }
          const float* raw = s.tout.data() + r * out_dim_;
          out_.sigma[s0 + r] = trunc_exp ? std::exp(std::min(raw[0], kTruncExpMax)) : Softplus(raw[0]);
          out_.beta[s0 + r] = std::min(cfg.beta_min + Softplus(raw[1]), cfg.beta_max);
        }
      }
    });
    CompositeInput in;
    in.offsets = samples_.offsets.data();
    in.n_rays = samples_.NumRays();
    in.sigma = out_.sigma.data();
    in.rgb = out_.rgb.data();
    in.beta = out_.beta.data();
    in.t_start = samples_.t_start.data();
    in.t_end = samples_.t_end.data();
    for (int c = 0; c < 3; ++c) in.background[c] = model_.background[c];
    in.beta_min = model_.beta_min;
    CompositeForward(in, ray_out, pool_);
    for (float& t : ray_out->depth) t *= model_.box.scale;
  }

 private:
  struct Scratch {
    std::vector<float> pos, dirs, tout, cin, rgb;
    std::vector<std::vector<float>> trunk_hidden, color_hidden;
  };
  train::ModelView model_;
  DualHeadField* field_;
  ThreadPool* pool_;
  std::unique_ptr<FrequencyEncoding> dir_freq_;
  int enc_dim_ = 0, dir_dim_ = 0, out_dim_ = 0, geo_begin_ = 0, geo_dim_ = 0, color_in_ = 0;
  int threads_ = 1;
  std::vector<Scratch> scratch_;
  RaySamples samples_;
  std::vector<float> enc_, dir_enc_;
  FieldOutput out_;
};

}  // namespace

McDropoutSummary RenderUncertainty(const train::ModelView& model, const float* origins_in_world,
                                   const float* directions_in_world, int64_t n,
                                   const McDropoutOptions& options, UncertaintyRays* out,
                                   ThreadPool* pool) {
  std::string error;
  if (!options.IsValid(&error)) {
    throw UserError("MC-Dropout options", error, std::to_string(options.passes), "K ≥ 2");
  }
  THROW_CHECK(model.field != nullptr);
  THROW_CHECK_GE(n, 0);
  const auto t0 = std::chrono::steady_clock::now();
  McDropoutSummary summary;
  summary.passes = options.passes;
  summary.dropout_p = model.field->DropoutProbability();
  summary.rays = n;
  summary.shared_encoding = options.share_encoding && CanShareEncoding(model);
  out->Resize(n);
  Accumulator acc;
  std::unique_ptr<SharedEncodingRenderer> shared;
  if (summary.shared_encoding) shared = std::make_unique<SharedEncodingRenderer>(model, pool);
  RayOutput ray_out;
  train::RenderResult result;
  for (int64_t begin = 0; begin < n; begin += options.tile_rays) {
    const int64_t m = std::min(options.tile_rays, n - begin);
    const float* o = origins_in_world + 3 * begin;
    const float* d = directions_in_world + 3 * begin;
    acc.Reset(m);
    if (shared) summary.samples += shared->PrepareTile(o, d, m);
    for (int k = 0; k < options.passes; ++k) {
      const DropoutMode mode = DropoutMode::FixedPass(DeriveSeed(options.seed, k));
      if (shared) {
        shared->RunPass(mode, &ray_out);
        acc.Add(ray_out.rgb.data(), ray_out.u_al.data(), ray_out.depth.data(),
                ray_out.opacity.data(), m);
      } else {
        train::RenderRays(model, o, d, m, mode, &result, pool, m);
        if (k == 0) summary.samples += result.num_samples;
        acc.Add(result.rgb.data(), result.u_al.data(), result.depth.data(), result.opacity.data(),
                m);
      }
    }
    acc.Finish(begin, m, out);
  }
  summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  summary.message = fmt::format("MC-Dropout: K = {} passes, p = {:.3g}, {} rays, {:.1f} samples/ray, "
                                "{} path, {:.2f} s",
                                summary.passes, summary.dropout_p, n,
                                n > 0 ? double(summary.samples) / n : 0.0,
                                summary.shared_encoding ? "shared-encoding" : "generic",
                                summary.seconds);
  return summary;
}

}  // namespace plantnerf::uncertainty
