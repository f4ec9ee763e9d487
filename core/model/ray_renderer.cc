#include "core/model/ray_renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include <fmt/format.h>

#include "core/util/check.h"
#include "core/util/rng.h"

namespace plantnerf::model {

bool SamplingOptions::IsValid(std::string* error) const {
  if (mode != "march" && mode != "hierarchical") {
    if (error) *error = fmt::format("sampling mode must be march or hierarchical (got {})", mode);
    return false;
  }
  if (coarse_samples < 1 || coarse_samples > 4096 || fine_samples < 0 || fine_samples > 4096) {
    if (error) *error = "coarse_samples must lie in [1, 4096] and fine_samples in [0, 4096]";
    return false;
  }
  return march.IsValid(error);
}

Json SamplingOptions::ToJson() const {
  return Json{{"mode", mode},
              {"step_size", march.step_size},
              {"cone_angle", march.cone_angle},
              {"max_step_size", march.max_step_size},
              {"max_samples_per_ray", march.max_samples_per_ray},
              {"coarse_samples", coarse_samples},
              {"fine_samples", fine_samples}};
}

SamplingOptions SamplingOptions::FromJson(const Json& j, const std::string& context) {
  SamplingOptions o;
  if (j.is_null()) return o;
  if (!j.is_object()) throw UserError(context, "must be a JSON object", DescribeJson(j), "an object");
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& k = it.key();
    if (k == "mode") {
      o.mode = JsonGet<std::string>(j, k, context, "\"march\" or \"hierarchical\"");
    } else if (k == "step_size") {
      o.march.step_size = static_cast<float>(JsonGetFinite(j, k, context));
    } else if (k == "cone_angle") {
      o.march.cone_angle = static_cast<float>(JsonGetFinite(j, k, context));
    } else if (k == "max_step_size") {
      o.march.max_step_size = static_cast<float>(JsonGetFinite(j, k, context));
    } else if (k == "max_samples_per_ray") {
      o.march.max_samples_per_ray = JsonGet<int>(j, k, context, "an integer");
    } else if (k == "coarse_samples") {
      o.coarse_samples = JsonGet<int>(j, k, context, "an integer");
    } else if (k == "fine_samples") {
      o.fine_samples = JsonGet<int>(j, k, context, "an integer");
    } else {
      throw UserError(context, "unknown sampling option \"" + k + "\"", DescribeJson(it.value()),
                      "mode, step_size, cone_angle, max_step_size, max_samples_per_ray, "
                      "coarse_samples or fine_samples");
    }
  }
  std::string error;
  if (!o.IsValid(&error)) throw UserError(context, error);
  return o;
}


CompositeInput MakeCompositeInput(const ModelView& model, const RaySamples& samples,
                                  const FieldOutput& out) {
  CompositeInput in;
  in.offsets = samples.offsets.data();
  in.n_rays = samples.NumRays();
  in.sigma = out.sigma.data();
  in.rgb = out.rgb.data();
  in.beta = out.beta.data();
  in.t_start = samples.t_start.data();
  in.t_end = samples.t_end.data();
  for (int c = 0; c < 3; ++c) in.background[c] = model.background[c];
  in.background_per_ray = model.background_per_ray;
  in.beta_min = model.beta_min;
  return in;
}

void ForwardSamples(Field* field, const RaySamples& samples, const DropoutMode& dropout,
                    FieldOutput* out, FieldWorkspace* ws) {
  const int64_t ns = samples.NumSamples();
  out->Resize(ns);
  if (ns == 0) return;
  field->Forward(samples.positions.data(), samples.directions.data(), ns, dropout, out, ws);
}

int64_t RenderChunkRays(const ModelView& model, int64_t chunk_rays) {
  THROW_CHECK(model.field != nullptr);
  const bool hierarchical = model.sampling.Hierarchical();
  const int64_t per_ray = hierarchical
                              ? int64_t{model.sampling.coarse_samples} + model.sampling.fine_samples
                              : int64_t{model.sampling.march.max_samples_per_ray};
  int64_t per_sample = model.field->WorkspaceBytesPerSample();
  if (hierarchical && model.coarse_field != nullptr)
    per_sample = std::max(per_sample, model.coarse_field->WorkspaceBytesPerSample());
  per_sample += 64;  // the samples (position, direction, interval) and compositing weights
  const int64_t bound = kRenderChunkBytes / std::max<int64_t>(1, per_ray * per_sample);
  return std::max<int64_t>(1, std::min(chunk_rays, bound));
}

void RenderRays(const ModelView& model, const float* origins_in_world,
                const float* directions_in_world, int64_t n, const DropoutMode& dropout,
                RenderResult* out, ThreadPool* pool, int64_t chunk_rays) {
  THROW_CHECK(model.field != nullptr);
  THROW_CHECK_GT(chunk_rays, 0);
  chunk_rays = RenderChunkRays(model, chunk_rays);
  out->rgb.resize(3 * n);
  out->u_al.resize(n);
  out->depth.resize(n);
  out->opacity.resize(n);
  out->num_samples = 0;
  const bool hierarchical = model.sampling.Hierarchical();
  THROW_CHECK(!hierarchical || model.coarse_field != nullptr);
  auto ws = model.field->MakeWorkspace();
  auto coarse_ws = hierarchical ? model.coarse_field->MakeWorkspace() : nullptr;
  RaySamples coarse, samples;
  FieldOutput field_out;
  RayOutput ray_out;
  MarchOptions march = model.sampling.march;
  march.jitter = false;
  for (int64_t begin = 0; begin < n; begin += chunk_rays) {
    const int64_t m = std::min(chunk_rays, n - begin);
    const float* o = origins_in_world + 3 * begin;
    const float* d = directions_in_world + 3 * begin;
    ModelView chunk = model;
    if (chunk.background_per_ray != nullptr) chunk.background_per_ray += 3 * begin;
    if (hierarchical) {
      SampleStratified(o, d, m, model.box, model.sampling.coarse_samples, false, 0, &coarse, pool);
      ForwardSamples(model.coarse_field, coarse, DropoutMode::Off(), &field_out, coarse_ws.get());
      CompositeForward(MakeCompositeInput(chunk, coarse, field_out), &ray_out, pool);
      out->num_samples += coarse.NumSamples();
      SampleImportance(coarse, ray_out.weights.data(), model.sampling.fine_samples, false, 0,
                       &samples, pool);
    } else {
      MarchRays(o, d, m, model.box, model.grid, march, 0, &samples, pool);
    }
    ForwardSamples(model.field, samples, dropout, &field_out, ws.get());
    CompositeForward(MakeCompositeInput(chunk, samples, field_out), &ray_out, pool);
    out->num_samples += samples.NumSamples();
    std::copy(ray_out.rgb.begin(), ray_out.rgb.end(), out->rgb.begin() + 3 * begin);
    std::copy(ray_out.u_al.begin(), ray_out.u_al.end(), out->u_al.begin() + begin);
    std::copy(ray_out.opacity.begin(), ray_out.opacity.end(), out->opacity.begin() + begin);
    for (int64_t r = 0; r < m; ++r) out->depth[begin + r] = ray_out.depth[r] * model.box.scale;
  }
}

double PsnrFromMse(double mse) {
  if (std::isnan(mse)) return std::numeric_limits<double>::quiet_NaN();
  if (mse <= 0.0) return std::numeric_limits<double>::infinity();
  return -10.0 * std::log10(mse);
}

}  // namespace plantnerf::model
