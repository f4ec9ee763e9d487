#include "core/guidance/field_view_uncertainty.h"

#include <fmt/format.h>

#include "core/util/check.h"
#include "core/util/rng.h"

namespace plantnerf::guidance {

bool FieldViewOptions::IsValid(std::string* error) const {
  if (mc_passes < 2) {
    if (error) *error = fmt::format("mc_passes must be >= 2 (got {})", mc_passes);
    return false;
  }
  if (!(min_opacity > 0.0f && min_opacity <= 1.0f)) {
    if (error) *error = fmt::format("min_opacity must be in (0, 1] (got {})", min_opacity);
    return false;
  }
  return true;
}

ViewMaps RenderUncertaintyMaps(const model::ModelView& model, const Camera& camera,
                               const Rigid3& cam_from_world, const FieldViewOptions& options,
                               ThreadPool* pool, const ViewCoverage* coverage) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("guidance view options", error);
  const int w = camera.width, h = camera.height;
  const int64_t n = static_cast<int64_t>(w) * h;
  std::vector<float> origins, directions;
  AppendPixelRays(camera, cam_from_world, &origins, &directions);
  ViewMaps maps;
  maps.width = w;
  maps.height = h;
  maps.u_al.assign(n, 0.0f);
  maps.u_ep.assign(n, 0.0f);
  maps.opacity.assign(n, 0.0f);
  maps.distance.assign(n, 0.0f);
  std::vector<double> mean(3 * n, 0.0), m2(n, 0.0), depth(n, 0.0);
  model::RenderResult r;
  const int K = options.mc_passes;
  for (int k = 0; k < K; ++k) {
    model::RenderRays(model, origins.data(), directions.data(), n,
                      DropoutMode::FixedPass(DeriveSeed(options.seed, k)), &r, pool);
    for (int64_t p = 0; p < n; ++p) {
      double dsq = 0.0;
      for (int c = 0; c < 3; ++c) {
        const double v = r.rgb[3 * p + c];
        const double delta = v - mean[3 * p + c];
        mean[3 * p + c] += delta / (k + 1);
        dsq += delta * (v - mean[3 * p + c]);
      }
      m2[p] += dsq;
      maps.u_al[p] += r.u_al[p] / K;
      maps.opacity[p] += r.opacity[p] / K;
      depth[p] += r.depth[p] / K;
    }
  }
  for (int64_t p = 0; p < n; ++p) {
    maps.u_ep[p] = static_cast<float>(m2[p] / (3.0 * (K - 1)));  // per channel (trace / 3)
    if (maps.opacity[p] > 0) maps.distance[p] = static_cast<float>(depth[p] / maps.opacity[p]);
  }
  if (coverage != nullptr) {
    maps.coverage_deg.assign(n, 0.0f);
    for (int64_t p = 0; p < n; ++p) {
      if (maps.opacity[p] < options.min_opacity) continue;
      const Eigen::Vector3d o(origins[3 * p], origins[3 * p + 1], origins[3 * p + 2]);
      const Eigen::Vector3d d(directions[3 * p], directions[3 * p + 1], directions[3 * p + 2]);
      maps.coverage_deg[p] = coverage->AngleDeg(o, d, maps.distance[p]);
    }
  }
  return maps;
}

ViewUncertaintyFn FieldViewUncertainty(const model::ModelView& model, const FieldViewOptions& options,
                                       ThreadPool* pool, const ViewCoverage* coverage) {
  return [model, options, pool, coverage](const Camera& camera, const Rigid3& cam_from_world) {
    const ViewMaps maps = RenderUncertaintyMaps(model, camera, cam_from_world, options, pool, coverage);
    ViewUncertainty u;
    double angle = 0, unseen = 0;
    int64_t count = 0;
    for (size_t p = 0; p < maps.u_ep.size(); ++p) {
      if (maps.opacity[p] < options.min_opacity) continue;
      u.mean_u_ep += maps.u_ep[p];
      u.mean_u_al += maps.u_al[p];
      if (coverage != nullptr) {
        angle += maps.coverage_deg[p];
        unseen += maps.coverage_deg[p] >= 180.0f;
      }
      ++count;
    }
    u.plant_pixels = count;
    if (count > 0) {
      u.mean_u_ep /= count;
      u.mean_u_al /= count;
    }
    if (coverage != nullptr) {
      u.coverage_deg = count > 0 ? angle / count : 0.0;
      u.unseen_fraction = count > 0 ? unseen / count : 0.0;
    }
    return u;
  };
}

}  // namespace plantnerf::guidance
