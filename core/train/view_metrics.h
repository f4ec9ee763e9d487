// Whole-image quality of a trained model: renders every pixel of chosen views (deterministic,
// no dropout) and scores them against their images with PSNR and SSIM. The trainer uses it for
// the held-out SSIM of its summary; `plantnerf render` for render.json.
//
// SSIM itself lives in core/eval (image_metrics.h), which comes after core/train in the module
// order, so callers pass it in as a function (the CLI passes eval::Ssim with its defaults:
// 11×11 Gaussian window, σ = 1.5, per channel, valid windows only). Without it SSIM is NaN.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "core/model/ray_renderer.h"
#include "core/train/train_options.h"
#include "core/model/training_data.h"
#include "core/util/threads.h"

namespace plantnerf::train {

// Mean SSIM of two RGB float images (width × height × 3, interleaved, values in [0, 1]).
using SsimFunction = std::function<double(const float* a, const float* b, int width, int height)>;

// Renders each view in `views` (indices into data.views()) at full resolution and returns its
// PSNR and, when `ssim` is set, SSIM against the view's image. `renders`, if not null, receives
// the render of each view (same order). Views smaller than the SSIM window get NaN SSIM (and no
// exception) so that tiny test scenes still report PSNR.
std::vector<ViewMetrics> EvaluateViews(const model::ModelView& model, const model::TrainingData& data,
                                       const std::vector<int>& views, const SsimFunction& ssim,
                                       ThreadPool* pool,
                                       std::vector<model::RenderResult>* renders = nullptr);

// Mean PSNR and mean SSIM over `metrics` (NaN when empty / when no view has that metric).
double MeanPsnr(const std::vector<ViewMetrics>& metrics);
double MeanSsim(const std::vector<ViewMetrics>& metrics);
// PSNR over the plant pixels of all views with a mask, pooled (every plant pixel counts once);
// NaN when no view has plant pixels.
double PooledPlantPsnr(const std::vector<ViewMetrics>& metrics);

}  // namespace plantnerf::train
