#include "core/train/view_metrics.h"

#include <cmath>
#include <limits>

#include "core/train/losses.h"
#include "core/util/check.h"

namespace plantnerf::train {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double MeanOf(const std::vector<ViewMetrics>& metrics, double ViewMetrics::*member) {
  double sum = 0;
  int count = 0;
  for (const ViewMetrics& m : metrics) {
    if (std::isfinite(m.*member)) sum += m.*member, ++count;
  }
  return count > 0 ? sum / count : kNaN;
}

}  // namespace

std::vector<ViewMetrics> EvaluateViews(const model::ModelView& model, const model::TrainingData& data,
                                       const std::vector<int>& views, const SsimFunction& ssim,
                                       ThreadPool* pool, std::vector<model::RenderResult>* renders) {
  std::vector<ViewMetrics> out;
  if (renders) renders->clear();
  model::RayBatch rays;
  for (int v : views) {
    THROW_CHECK_MSG(v >= 0 && v < static_cast<int>(data.views().size()), "view {}", v);
    const model::TrainingView& view = data.views()[v];
    data.ViewRays(v, &rays);
    model::RenderResult r;
    // Hierarchical (paper) models keep 192 samples × ~2.5k activations per ray: small chunks
    // (8192 rays would hold ~16 GB of activations).
    const int64_t chunk_rays = model.sampling.Hierarchical() ? 512 : 8192;
    model::ModelView view_model = model;
    view_model.background_per_ray = rays.background.empty() ? nullptr : rays.background.data();
    model::RenderRays(view_model, rays.origins.data(), rays.directions.data(), rays.size(),
                      DropoutMode::Off(), &r, pool, chunk_rays);
    ViewMetrics m;
    m.view = v;
    m.name = view.name;
    m.heldout = view.heldout;
    double sq = 0;
    for (size_t i = 0; i < rays.rgb.size(); ++i) {
      const double d = static_cast<double>(r.rgb[i]) - rays.rgb[i];
      sq += d * d;
    }
    m.psnr = model::PsnrFromMse(sq / static_cast<double>(std::max<size_t>(1, rays.rgb.size())));
    if (view.mask.size() * 3 == rays.rgb.size()) {
      double plant_sq = 0;
      for (size_t p = 0; p < view.mask.size(); ++p) {
        if (!view.mask[p]) continue;
        ++m.plant_pixels;
        for (size_t c = 3 * p; c < 3 * p + 3; ++c) {
          const double d = static_cast<double>(r.rgb[c]) - rays.rgb[c];
          plant_sq += d * d;
        }
      }
      if (m.plant_pixels > 0) m.psnr_plant = model::PsnrFromMse(plant_sq / (3.0 * m.plant_pixels));
    }
    const int w = view.camera.width, h = view.camera.height;
    constexpr int kSsimWindow = 11;  // eval::SsimOptions' default window
    if (ssim && w >= kSsimWindow && h >= kSsimWindow) {
      m.ssim = ssim(r.rgb.data(), rays.rgb.data(), w, h);
    }
    out.push_back(m);
    if (renders) renders->push_back(std::move(r));
  }
  return out;
}

double MeanPsnr(const std::vector<ViewMetrics>& metrics) { return MeanOf(metrics, &ViewMetrics::psnr); }
double MeanSsim(const std::vector<ViewMetrics>& metrics) { return MeanOf(metrics, &ViewMetrics::ssim); }

double PooledPlantPsnr(const std::vector<ViewMetrics>& metrics) {
  double sq = 0, n = 0;
  for (const ViewMetrics& m : metrics) {
    if (m.plant_pixels <= 0 || !std::isfinite(m.psnr_plant)) continue;
    sq += static_cast<double>(m.plant_pixels) * std::pow(10.0, -m.psnr_plant / 10.0);
    n += static_cast<double>(m.plant_pixels);
  }
  return n > 0 ? model::PsnrFromMse(sq / n) : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace plantnerf::train
