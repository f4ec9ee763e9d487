#include "core/io/heatmap.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/util/check.h"
#include "core/util/file.h"

namespace plantnerf {

namespace {

constexpr int kNumColormaps = 3;

int OpenCvColormap(Colormap colormap) {
  switch (colormap) {
    case Colormap::kTurbo:
      return cv::COLORMAP_TURBO;
    case Colormap::kMagma:
      return cv::COLORMAP_MAGMA;
    case Colormap::kViridis:
      break;
  }
  return cv::COLORMAP_VIRIDIS;
}

std::array<std::array<Rgb8, 256>, kNumColormaps> BuildTables() {
  std::array<std::array<Rgb8, 256>, kNumColormaps> tables{};
  cv::Mat ramp(1, 256, CV_8UC1);
  for (int i = 0; i < 256; ++i) ramp.at<uint8_t>(0, i) = static_cast<uint8_t>(i);
  for (int m = 0; m < kNumColormaps; ++m) {
    cv::Mat bgr;
    cv::applyColorMap(ramp, bgr, OpenCvColormap(static_cast<Colormap>(m)));
    for (int i = 0; i < 256; ++i) {
      const cv::Vec3b c = bgr.at<cv::Vec3b>(0, i);
      tables[m][i] = {c[2], c[1], c[0]};
    }
  }
  return tables;
}

void SetPixel(Rgb8Image* image, int x, int y, const Rgb8& c) {
  const size_t i = (static_cast<size_t>(y) * image->width + x) * 3;
  image->rgb[i] = c[0];
  image->rgb[i + 1] = c[1];
  image->rgb[i + 2] = c[2];
}

void RequireMap(std::span<const float> values, int width, int height) {
  if (width <= 0 || height <= 0 || values.size() != static_cast<size_t>(width) * height) {
    throw UserError("heatmap", "map size does not match its buffer",
                    fmt::format("{}x{} with {} values", width, height, values.size()),
                    "width·height values");
  }
}

std::string TickText(double v) { return fmt::format("{:.3g}", v); }

}  // namespace

std::string_view ColormapName(Colormap colormap) {
  switch (colormap) {
    case Colormap::kTurbo:
      return "turbo";
    case Colormap::kMagma:
      return "magma";
    case Colormap::kViridis:
      break;
  }
  return "viridis";
}

Colormap ParseColormap(std::string_view name, const std::string& where) {
  if (name == "viridis") return Colormap::kViridis;
  if (name == "turbo") return Colormap::kTurbo;
  if (name == "magma") return Colormap::kMagma;
  throw UserError(where, "unknown colormap", std::string(name), "viridis, turbo or magma");
}

const std::array<Rgb8, 256>& ColormapTable(Colormap colormap) {
  static const std::array<std::array<Rgb8, 256>, kNumColormaps> tables = BuildTables();
  return tables[static_cast<int>(colormap)];
}

Rgb8 ColormapColor(Colormap colormap, double t) {
  if (std::isnan(t)) t = 0.0;
  const int i = static_cast<int>(std::lround(std::clamp(t, 0.0, 1.0) * 255.0));
  return ColormapTable(colormap)[i];
}

bool HeatmapOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (!auto_range &&
      !(std::isfinite(min_value) && std::isfinite(max_value) && min_value < max_value)) {
    return fail(
        fmt::format("need finite min_value < max_value, got {} and {}", min_value, max_value));
  }
  if (!(upper_percentile > 0.0 && upper_percentile <= 100.0)) {
    return fail(fmt::format("upper_percentile must be in (0, 100], got {}", upper_percentile));
  }
  return true;
}

HeatmapRange ResolveHeatmapRange(std::span<const float> values, const HeatmapOptions& options) {
  HeatmapRange range{options.min_value, options.max_value};
  if (options.auto_range) {
    std::vector<float> finite;
    finite.reserve(values.size());
    for (float v : values) {
      if (std::isfinite(v)) finite.push_back(v);
    }
    if (finite.empty()) return {0.0, 1.0};
    const size_t k =
        static_cast<size_t>(std::ceil(options.upper_percentile / 100.0 * finite.size()) - 1);
    std::nth_element(finite.begin(), finite.begin() + k, finite.end());
    range.max_value = finite[k];
    range.min_value = *std::min_element(finite.begin(), finite.end());
  }
  if (!(range.max_value > range.min_value)) {
    const double pad = std::max(1e-12, std::abs(range.min_value) * 1e-6);
    range.max_value = range.min_value + pad;
  }
  return range;
}

Rgb8Image ColorizeMap(std::span<const float> values, int width, int height,
                      const HeatmapOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("heatmap options", error);
  RequireMap(values, width, height);
  const HeatmapRange range = ResolveHeatmapRange(values, options);
  const std::array<Rgb8, 256>& table = ColormapTable(options.colormap);
  const double scale = 255.0 / (range.max_value - range.min_value);
  Rgb8Image image{width, height, std::vector<uint8_t>(static_cast<size_t>(width) * height * 3)};
  for (size_t i = 0; i < values.size(); ++i) {
    const float v = values[i];
    Rgb8 c;
    if (std::isnan(v)) {
      c = options.nan_color;
    } else if (std::isinf(v) && v > 0) {
      c = options.inf_color;
    } else {
      const double t = std::clamp((v - range.min_value) * scale, 0.0, 255.0);
      c = table[static_cast<int>(std::lround(t))];
    }
    std::copy(c.begin(), c.end(), image.rgb.begin() + 3 * i);
  }
  return image;
}

Rgb8Image RenderHeatmap(std::span<const float> values, int width, int height,
                        const HeatmapOptions& options) {
  const Rgb8Image map = ColorizeMap(values, width, height, options);
  if (!options.colorbar) return map;
  const HeatmapRange range = ResolveHeatmapRange(values, options);
  const std::string title =
      options.units.empty() ? options.label : fmt::format("{} [{}]", options.label, options.units);
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  const double font_scale = 0.4;
  int baseline = 0;
  const cv::Size title_size = cv::getTextSize(title, font, font_scale, 1, &baseline);
  int tick_width = 0;
  for (int i = 0; i <= 4; ++i) {
    const double v = range.min_value + (range.max_value - range.min_value) * i / 4.0;
    tick_width =
        std::max(tick_width, cv::getTextSize(TickText(v), font, font_scale, 1, &baseline).width);
  }
  const int margin = 10, bar_w = 16, title_h = title_size.height + 10;
  const int bar_x = width + margin;
  const int panel_w = std::max(bar_w + 6 + tick_width, title_size.width) + 2 * margin;
  const int canvas_w = width + panel_w;
  const int canvas_h = std::max(height, 140);
  cv::Mat canvas(canvas_h, canvas_w, CV_8UC3, cv::Scalar(255, 255, 255));  // RGB order in memory
  for (int y = 0; y < height; ++y) {
    std::memcpy(canvas.ptr<uint8_t>(y), map.rgb.data() + static_cast<size_t>(y) * width * 3,
                static_cast<size_t>(width) * 3);
  }
  const cv::Scalar black(0, 0, 0);
  cv::putText(canvas, title, {bar_x, title_size.height + 4}, font, font_scale, black, 1,
              cv::LINE_AA);
  const int bar_top = title_h + 4;
  const int bar_bottom = canvas_h - 10;
  const std::array<Rgb8, 256>& table = ColormapTable(options.colormap);
  for (int y = bar_top; y <= bar_bottom; ++y) {
    const double t = static_cast<double>(bar_bottom - y) / std::max(1, bar_bottom - bar_top);
    const Rgb8& c = table[static_cast<int>(std::lround(t * 255.0))];
    for (int x = bar_x; x < bar_x + bar_w; ++x) {
      uint8_t* p = canvas.ptr<uint8_t>(y) + 3 * x;
      p[0] = c[0];
      p[1] = c[1];
      p[2] = c[2];
    }
  }
  cv::rectangle(canvas, {bar_x - 1, bar_top - 1}, {bar_x + bar_w, bar_bottom + 1}, black, 1);
  for (int i = 0; i <= 4; ++i) {
    const double v = range.min_value + (range.max_value - range.min_value) * i / 4.0;
    const int y = bar_bottom - (bar_bottom - bar_top) * i / 4;
    cv::line(canvas, {bar_x + bar_w, y}, {bar_x + bar_w + 3, y}, black, 1);
    cv::putText(canvas, TickText(v), {bar_x + bar_w + 6, y + 4}, font, font_scale, black, 1,
                cv::LINE_AA);
  }
  Rgb8Image out{canvas_w, canvas_h,
                std::vector<uint8_t>(static_cast<size_t>(canvas_w) * canvas_h * 3)};
  for (int y = 0; y < canvas_h; ++y) {
    std::memcpy(out.rgb.data() + static_cast<size_t>(y) * canvas_w * 3, canvas.ptr<uint8_t>(y),
                static_cast<size_t>(canvas_w) * 3);
  }
  return out;
}

void WriteHeatmapPng(const std::filesystem::path& path, std::span<const float> values, int width,
                     int height, const HeatmapOptions& options) {
  const Rgb8Image image = RenderHeatmap(values, width, height, options);
  cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<uint8_t*>(image.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  AtomicFile file(path);
  bool ok = false;
  try {
    ok = cv::imwrite(file.temp_path().string(), bgr);
  } catch (const cv::Exception& e) {
    throw UserError(path.string(), "cannot write heatmap PNG", e.what(), "a writable .png path");
  }
  if (!ok) throw UserError(path.string(), "cannot write heatmap PNG", "", "a writable .png path");
  file.Commit();
}

}  // namespace plantnerf
