#include "ui/view_image.h"

#include <algorithm>
#include <cmath>

#include "core/util/check.h"

namespace plantnerf::ui {
namespace {

Rgb8Image Filled(int width, int height, Rgb8 color) {
  Rgb8Image image;
  image.width = width;
  image.height = height;
  image.rgb.resize(static_cast<size_t>(width) * height * 3);
  for (size_t i = 0; i < image.rgb.size(); i += 3) {
    image.rgb[i] = color[0];
    image.rgb[i + 1] = color[1];
    image.rgb[i + 2] = color[2];
  }
  return image;
}

// Diagonal stripes of kInfiniteStripeA / B, 8 px wide.
Rgb8Image InfiniteStripes(int width, int height) {
  Rgb8Image image = Filled(width, height, kInfiniteStripeA);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      if (((x + y) / 8) % 2 == 1) {
        const size_t i = (static_cast<size_t>(y) * width + x) * 3;
        image.rgb[i] = kInfiniteStripeB[0];
        image.rgb[i + 1] = kInfiniteStripeB[1];
        image.rgb[i + 2] = kInfiniteStripeB[2];
      }
    }
  }
  return image;
}

void Heat(const std::vector<float>& values, const AppState& state, Colormap colormap,
          const std::string& label, const std::string& units, ViewImage* out) {
  HeatmapOptions o;
  o.colormap = colormap;
  o.label = label;
  o.units = units;
  o.colorbar = false;
  const HeatmapRange range = ResolveHeatmapRange(values, o);
  o.auto_range = false;
  o.min_value = range.min_value;
  o.max_value = range.max_value;
  out->image = ColorizeMap(values, state.maps.view.width, state.maps.view.height, o);
  out->has_colorbar = true;
  out->colormap = colormap;
  out->min_value = range.min_value;
  out->max_value = range.max_value;
  out->label = label;
  out->units = units;
}

constexpr Rgb8 kGrey = {90, 90, 90};

// A grey picture of the view with `notice` when the mode's data is missing.
void Missing(const ViewMaps& m, const std::string& notice, ViewImage* out) {
  out->image = Filled(m.width, m.height, kGrey);
  out->notice = notice;
}

constexpr const char* kNoGroundTruth = "no ground truth for this view (not a held-out view)";

void FillRgb(const AppState& state, Colormap, ViewImage* out) {
  const ViewMaps& m = state.maps.view;
  out->image = Filled(m.width, m.height, kGrey);
  for (size_t i = 0; i < m.rgb.size(); ++i) {
    out->image.rgb[i] = static_cast<uint8_t>(std::lround(255.0f * std::clamp(m.rgb[i], 0.0f, 1.0f)));
  }
  out->label = "RGB";
}

void FillDepth(const AppState& state, Colormap, ViewImage* out) {
  if (state.maps.view.depth.empty()) return Missing(state.maps.view, "no depth map for this view", out);
  Heat(state.maps.view.depth, state, Colormap::kMagma, "depth", "world units", out);
}

void FillUAl(const AppState& state, Colormap colormap, ViewImage* out) {
  Heat(state.maps.view.u_al, state, colormap, "U_al", "colour units² per channel", out);
}

void FillUEp(const AppState& state, Colormap colormap, ViewImage* out) {
  Heat(state.maps.view.u_ep, state, colormap, "U_ep", "colour units² per channel", out);
}

void FillUTotal(const AppState& state, Colormap colormap, ViewImage* out) {
  Heat(state.maps.view.u_total, state, colormap, "U_total", "colour units² per channel", out);
}

void FillHalfWidth(const AppState& state, Colormap, ViewImage* out) {
  const ViewMaps& m = state.maps.view;
  if (state.interval.q_hat_infinite || state.interval.half_width.size() != static_cast<size_t>(m.width) * m.height) {
    out->image = InfiniteStripes(m.width, m.height);
    out->label = "half-width";
    out->notice = state.interval.q_hat_text;
    return;
  }
  Heat(state.interval.half_width, state, Colormap::kTurbo, "half-width", "colour units", out);
}

void FillError(const AppState& state, Colormap, ViewImage* out) {
  const ViewMaps& m = state.maps.view;
  if (m.gt.empty()) return Missing(m, kNoGroundTruth, out);
  const size_t n = static_cast<size_t>(m.width) * m.height;
  std::vector<float> error(n);
  for (size_t i = 0; i < n; ++i) {
    const float dr = m.rgb[3 * i] - m.gt[3 * i];
    const float dg = m.rgb[3 * i + 1] - m.gt[3 * i + 1];
    const float db = m.rgb[3 * i + 2] - m.gt[3 * i + 2];
    error[i] = std::sqrt(dr * dr + dg * dg + db * db);
  }
  Heat(error, state, Colormap::kMagma, "|error|", "colour units", out);
}

void FillMissMask(const AppState& state, Colormap, ViewImage* out) {
  const ViewMaps& m = state.maps.view;
  if (m.gt.empty()) return Missing(m, kNoGroundTruth, out);
  if (state.interval.q_hat_infinite) {
    out->image = InfiniteStripes(m.width, m.height);
    out->notice = state.interval.q_hat_text;
    return;
  }
  out->image = Filled(m.width, m.height, kCoveredColor);
  for (size_t i = 0; i < state.interval.view_scores.size(); ++i) {
    if (state.interval.view_scores[i] > state.interval.q_hat) {
      std::copy(kMissedColor.begin(), kMissedColor.end(), out->image.rgb.begin() + 3 * i);
    }
  }
  out->label = "miss mask";
}

void FillSplitAlEp(const AppState& state, Colormap colormap, ViewImage* out) {
  const ViewMaps& m = state.maps.view;
  HeatmapOptions o;
  o.colormap = colormap;
  const HeatmapRange range_al = ResolveHeatmapRange(m.u_al, o);
  const HeatmapRange range_ep = ResolveHeatmapRange(m.u_ep, o);
  o.auto_range = false;
  o.min_value = range_al.min_value;
  o.max_value = range_al.max_value;
  const Rgb8Image al = ColorizeMap(m.u_al, m.width, m.height, o);
  o.min_value = range_ep.min_value;
  o.max_value = range_ep.max_value;
  const Rgb8Image ep = ColorizeMap(m.u_ep, m.width, m.height, o);
  constexpr int kGap = 4;
  out->image = Filled(2 * m.width + kGap, m.height, {255, 255, 255});
  for (int y = 0; y < m.height; ++y) {
    std::copy_n(al.rgb.begin() + static_cast<size_t>(y) * m.width * 3, m.width * 3,
                out->image.rgb.begin() + static_cast<size_t>(y) * out->image.width * 3);
    std::copy_n(ep.rgb.begin() + static_cast<size_t>(y) * m.width * 3, m.width * 3,
                out->image.rgb.begin() + (static_cast<size_t>(y) * out->image.width + m.width + kGap) * 3);
  }
  out->has_colorbar = true;
  out->colormap = colormap;
  out->min_value = range_al.min_value;
  out->max_value = range_al.max_value;
  out->has_second_range = true;
  out->second_min_value = range_ep.min_value;
  out->second_max_value = range_ep.max_value;
  out->label = "U_al | U_ep";
  out->units = "colour units² per channel";
}

}  // namespace

const std::vector<DisplayModeInfo>& DisplayModes() {
  static const std::vector<DisplayModeInfo> modes = {
      {DisplayMode::kRgb, "rgb", "RGB (mean colour)", FillRgb},
      {DisplayMode::kDepth, "depth", "Depth", FillDepth},
      {DisplayMode::kUAl, "u_al", "U_al (aleatoric)", FillUAl},
      {DisplayMode::kUEp, "u_ep", "U_ep (epistemic)", FillUEp},
      {DisplayMode::kUTotal, "u_total", "U_total", FillUTotal},
      {DisplayMode::kHalfWidth, "half_width", "Interval half-width", FillHalfWidth},
      {DisplayMode::kError, "error", "Error vs ground truth", FillError},
      {DisplayMode::kMissMask, "miss", "Miss mask (GT outside interval)", FillMissMask},
      {DisplayMode::kSplitAlEp, "split", "Split U_al | U_ep", FillSplitAlEp},
  };
  return modes;
}

const DisplayModeInfo& DisplayModeEntry(DisplayMode mode) {
  const auto& modes = DisplayModes();
  THROW_CHECK_EQ(modes.size(), static_cast<size_t>(kNumDisplayModes));
  const DisplayModeInfo& info = modes[static_cast<int>(mode)];
  THROW_CHECK(info.mode == mode);
  return info;
}

ViewImage ComposeViewImage(const AppState& state, Colormap colormap) {
  ViewImage out;
  if (state.maps.view.empty()) {
    out.image = Filled(64, 48, kGrey);
    out.notice = "no maps: run `plantnerf uncertainty` on this project";
    return out;
  }
  DisplayModeEntry(state.mode).fill(state, colormap, &out);
  return out;
}

}  // namespace plantnerf::ui
