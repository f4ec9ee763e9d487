#include "core/uncertainty/mc_dropout.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>

#include <fmt/format.h>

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

bool CanShareEncoding(const model::ModelView& model) {
  return model.field != nullptr && !model.sampling.Hierarchical() &&
         model.field->MakeMultiPassEvaluator(nullptr) != nullptr;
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
      // Per-channel variance (the pipeline's convention, as β): the trace over RGB divided by 3.
      const float ep = static_cast<float>(std::max(0.0, m2[r] * inv_k1 / 3.0));
      const float al = static_cast<float>(u_al[r] * inv_k);
      out->u_ep[o] = ep;
      out->u_al[o] = al;
      out->u_total[o] = ep + al;
      out->depth[o] = static_cast<float>(depth[r] * inv_k);
      out->opacity[o] = static_cast<float>(opacity[r] * inv_k);
    }
  }
};

// The shared-encoding renderer: marches a tile once, has the field encode its samples once
// (Field::MakeMultiPassEvaluator), then runs each pass's networks and composites.
class SharedEncodingRenderer {
 public:
  SharedEncodingRenderer(const model::ModelView& model, ThreadPool* pool)
      : model_(model), pool_(pool), evaluator_(model.field->MakeMultiPassEvaluator(pool)) {
    THROW_CHECK(evaluator_ != nullptr);
  }

  // Marches and encodes a tile of m rays (once for all passes); `background` (m×3 or null) is
  // what the tile's rays see behind the scene.
  int64_t PrepareTile(const float* o, const float* d, int64_t m, const float* background) {
    model_.background_per_ray = background;
    MarchOptions march = model_.sampling.march;
    march.jitter = false;
    MarchRays(o, d, m, model_.box, model_.grid, march, 0, &samples_, pool_);
    const int64_t ns = samples_.NumSamples();
    evaluator_->Encode(samples_.positions.data(), samples_.directions.data(), ns);
    return ns;
  }

  // One pass over the prepared tile: the networks with the pass's masks, then compositing.
  void RunPass(const DropoutMode& mode, RayOutput* ray_out) {
    evaluator_->RunPass(mode, &out_);
    CompositeForward(model::MakeCompositeInput(model_, samples_, out_), ray_out, pool_);
    for (float& t : ray_out->depth) t *= model_.box.scale;
  }

 private:
  model::ModelView model_;
  ThreadPool* pool_;
  std::unique_ptr<MultiPassEvaluator> evaluator_;
  RaySamples samples_;
  FieldOutput out_;
};

}  // namespace

McDropoutSummary RenderUncertainty(const model::ModelView& model, const float* origins_in_world,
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
  model::RenderResult result;
  for (int64_t begin = 0; begin < n; begin += options.tile_rays) {
    const int64_t m = std::min(options.tile_rays, n - begin);
    const float* o = origins_in_world + 3 * begin;
    const float* d = directions_in_world + 3 * begin;
    model::ModelView tile_model = model;
    if (tile_model.background_per_ray != nullptr) tile_model.background_per_ray += 3 * begin;
    acc.Reset(m);
    if (shared) summary.samples += shared->PrepareTile(o, d, m, tile_model.background_per_ray);
    for (int k = 0; k < options.passes; ++k) {
      const DropoutMode mode = DropoutMode::FixedPass(DeriveSeed(options.seed, k));
      if (shared) {
        shared->RunPass(mode, &ray_out);
        acc.Add(ray_out.rgb.data(), ray_out.u_al.data(), ray_out.depth.data(),
                ray_out.opacity.data(), m);
      } else {
        model::RenderRays(tile_model, o, d, m, mode, &result, pool, m);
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
