#include "core/model/background_estimate.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <fmt/format.h>

#include "core/util/check.h"

namespace plantnerf::model {

bool BackgroundEstimateOptions::IsValid(std::string* error) const {
  if (!(border_fraction > 0 && border_fraction <= 0.25)) {
    return FailValidation(error, fmt::format("border_fraction: must lie in (0, 0.25] (got {})", border_fraction));
  }
  if (max_views < 1) return FailValidation(error, fmt::format("max_views: must be ≥ 1 (got {})", max_views));
  if (!(near_tolerance > 0 && near_tolerance <= 1)) {
    return FailValidation(error, fmt::format("near_tolerance: must lie in (0, 1] (got {})", near_tolerance));
  }
  return true;
}

std::string BackgroundEstimate::Describe() const {
  return fmt::format("background {:.3f},{:.3f},{:.3f} from the image borders ({:.0f} % of {} border "
                     "pixels agree)",
                     rgb[0], rgb[1], rgb[2], 100.0 * agreement, pixels);
}

BackgroundEstimate EstimateBackground(const TrainingData& data, const BackgroundEstimateOptions& options) {
  std::string error;
  THROW_CHECK_MSG(options.IsValid(&error), "{}", error);
  std::vector<int> views = data.train_views();
  if (views.empty()) {
    for (int i = 0; i < static_cast<int>(data.views().size()); ++i) views.push_back(i);
  }
  BackgroundEstimate out;
  if (views.empty()) return out;
  const size_t count = std::min<size_t>(views.size(), static_cast<size_t>(options.max_views));
  // 16-bit colour codes per channel: the median is exact and needs no float sort.
  std::vector<uint16_t> channel[3];
  for (size_t k = 0; k < count; ++k) {
    const TrainingView& v = data.views()[views[k * views.size() / count]];
    const int w = v.camera.width, h = v.camera.height;
    const int band = std::max(1, static_cast<int>(std::lround(options.border_fraction * std::min(w, h))));
    for (int row = 0; row < h; ++row) {
      const bool edge_row = row < band || row >= h - band;
      for (int col = 0; col < w; ++col) {
        if (!edge_row && col >= band && col < w - band) {
          col = w - band - 1;  // skip the interior of this row
          continue;
        }
        const size_t at = (static_cast<size_t>(row) * w + col) * 3;
        for (int c = 0; c < 3; ++c) channel[c].push_back(v.rgb[at + c]);
      }
    }
  }
  out.pixels = static_cast<int64_t>(channel[0].size());
  if (out.pixels == 0) return out;
  std::array<uint16_t, 3> median{};
  for (int c = 0; c < 3; ++c) {
    std::vector<uint16_t> sorted = channel[c];
    auto mid = sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2);
    std::nth_element(sorted.begin(), mid, sorted.end());
    median[c] = *mid;
    out.rgb[c] = static_cast<float>(median[c]) / 65535.0f;
  }
  const double tol = options.near_tolerance * 65535.0;
  int64_t agree = 0;
  for (size_t i = 0; i < channel[0].size(); ++i) {
    bool near = true;
    for (int c = 0; c < 3; ++c) near = near && std::abs(double(channel[c][i]) - median[c]) <= tol;
    agree += near ? 1 : 0;
  }
  out.agreement = static_cast<double>(agree) / static_cast<double>(out.pixels);
  return out;
}

}  // namespace plantnerf::model
