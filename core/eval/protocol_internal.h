// Helpers shared by the protocol's sources (protocol.cc, protocol_real.cc); not a public API.
#pragma once

#include <filesystem>

#include "core/conformal/evaluate.h"
#include "core/eval/protocol.h"

namespace plantnerf::eval {

// PSNR (model/train_summary.json, else the maps), SSIM of the held-out maps when asked, time.
PlantQuality ReadPlantQuality(const std::filesystem::path& dir, bool compute_ssim);

// One method's evaluation on one test plant as the protocol stores it.
PlantMethodMetrics MetricsOf(const conformal::MethodEvaluation& ev);

}  // namespace plantnerf::eval
