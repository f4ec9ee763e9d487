#include "ui/view_image.h"

#include <algorithm>
#include <cmath>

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
  out->image = ColorizeMap(values, state.maps.width, state.maps.height, o);
  out->has_colorbar = true;
  out->colormap = colormap;
  out->min_value = range.min_value;
  out->max_value = range.max_value;
  out->label = label;
  out->units = units;
}

}  // namespace

ViewImage ComposeViewImage(const AppState& state, Colormap colormap) {
  ViewImage out;
  const ViewMaps& m = state.maps;
  if (m.empty()) {
    out.image = Filled(64, 48, {90, 90, 90});
    out.notice = "no maps: run `plantnerf uncertainty` on this project";
    return out;
  }
  const size_t n = static_cast<size_t>(m.width) * m.height;
  const Rgb8 grey = {90, 90, 90};
  switch (state.mode) {
    case DisplayMode::kRgb: {
      out.image = Filled(m.width, m.height, grey);
      for (size_t i = 0; i < n * 3; ++i) {
        out.image.rgb[i] =
            static_cast<uint8_t>(std::lround(255.0f * std::clamp(m.rgb[i], 0.0f, 1.0f)));
      }
      out.label = "RGB";
      break;
    }
    case DisplayMode::kDepth:
      if (m.depth.empty()) {
        out.image = Filled(m.width, m.height, grey);
        out.notice = "no depth map for this view";
      } else {
        Heat(m.depth, state, Colormap::kMagma, "depth", "world units", &out);
      }
      break;
    case DisplayMode::kUAl:
      Heat(m.u_al, state, colormap, "U_al", "colour units²", &out);
      break;
    case DisplayMode::kUEp:
      Heat(m.u_ep, state, colormap, "U_ep", "colour units²", &out);
      break;
    case DisplayMode::kUTotal:
      Heat(m.u_total, state, colormap, "U_total", "colour units²", &out);
      break;
    case DisplayMode::kHalfWidth:
      if (state.q_hat_infinite || state.half_width.size() != n) {
        out.image = InfiniteStripes(m.width, m.height);
        out.label = "half-width";
        out.notice = state.q_hat_text;
      } else {
        Heat(state.half_width, state, Colormap::kTurbo, "half-width", "colour units", &out);
      }
      break;
    case DisplayMode::kError:
      if (m.gt.empty()) {
        out.image = Filled(m.width, m.height, grey);
        out.notice = "no ground truth for this view (not a held-out view)";
      } else {
        std::vector<float> error(n);
        for (size_t i = 0; i < n; ++i) {
          const float dr = m.rgb[3 * i] - m.gt[3 * i];
          const float dg = m.rgb[3 * i + 1] - m.gt[3 * i + 1];
          const float db = m.rgb[3 * i + 2] - m.gt[3 * i + 2];
          error[i] = std::sqrt(dr * dr + dg * dg + db * db);
        }
        Heat(error, state, Colormap::kMagma, "|error|", "colour units", &out);
      }
      break;
    case DisplayMode::kMissMask:
      if (m.gt.empty()) {
        out.image = Filled(m.width, m.height, grey);
        out.notice = "no ground truth for this view (not a held-out view)";
      } else if (state.q_hat_infinite) {
        out.image = InfiniteStripes(m.width, m.height);
        out.notice = state.q_hat_text;
      } else {
        out.image = Filled(m.width, m.height, kCoveredColor);
        for (size_t i = 0; i < n; ++i) {
          if (state.view_scores[i] > state.q_hat) {
            out.image.rgb[3 * i] = kMissedColor[0];
            out.image.rgb[3 * i + 1] = kMissedColor[1];
            out.image.rgb[3 * i + 2] = kMissedColor[2];
          }
        }
        out.label = "miss mask";
      }
      break;
    case DisplayMode::kSplitAlEp: {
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
      out.image = Filled(2 * m.width + kGap, m.height, {255, 255, 255});
      for (int y = 0; y < m.height; ++y) {
        std::copy_n(al.rgb.begin() + static_cast<size_t>(y) * m.width * 3, m.width * 3,
                    out.image.rgb.begin() + static_cast<size_t>(y) * out.image.width * 3);
        std::copy_n(ep.rgb.begin() + static_cast<size_t>(y) * m.width * 3, m.width * 3,
                    out.image.rgb.begin() +
                        (static_cast<size_t>(y) * out.image.width + m.width + kGap) * 3);
      }
      out.has_colorbar = true;
      out.colormap = colormap;
      out.min_value = range_al.min_value;
      out.max_value = range_al.max_value;
      out.has_second_range = true;
      out.second_min_value = range_ep.min_value;
      out.second_max_value = range_ep.max_value;
      out.label = "U_al | U_ep";
      out.units = "colour units²";
      break;
    }
  }
  return out;
}

}  // namespace plantnerf::ui
