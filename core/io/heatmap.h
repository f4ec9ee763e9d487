// CPU colormaps (viridis, turbo, magma) and heatmap pictures of float maps (U_al, U_ep, U_total,
// interval half-width, error) with a colour bar, tick values and a units label drawn into the
// image, for `plantnerf render --uncertainty` and reports. Colour tables are OpenCV's copies of
// matplotlib's viridis / magma and Google's turbo (256 entries each).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace plantnerf {

// A perceptual colormap.
enum class Colormap {
  kViridis = 0,  // default: perceptually uniform, colour-blind safe
  kTurbo = 1,    // rainbow-like, high contrast
  kMagma = 2,    // perceptually uniform, dark to light
};

// "viridis", "turbo" or "magma".
std::string_view ColormapName(Colormap colormap);
// Parses ColormapName's output; throws UserError(where, ...) for anything else.
Colormap ParseColormap(std::string_view name, const std::string& where);

// 8-bit RGB colour.
using Rgb8 = std::array<uint8_t, 3>;

// The 256-entry table of a colormap (index 0 = low end), RGB order.
const std::array<Rgb8, 256>& ColormapTable(Colormap colormap);
// The colour at t ∈ [0, 1] (clamped; NaN gives the low end), nearest table entry.
Rgb8 ColormapColor(Colormap colormap, double t);

// Options of a heatmap picture.
struct HeatmapOptions {
  Colormap colormap = Colormap::kViridis;  // colour table
  double min_value = 0.0;                  // value at the low end of the bar (when !auto_range)
  double max_value = 1.0;                  // value at the high end of the bar (when !auto_range)
  bool auto_range = true;                  // range from the finite values (see upper_percentile)
  double upper_percentile = 99.0;  // auto range: low end = min, high end = this percentile of
                                   // the finite values (robust against a few huge values), (0, 100]
  std::string label = "U_total";   // what the map shows, drawn above the colour bar
  std::string units = "variance";  // units, drawn as "[units]" after the label
  bool colorbar = true;            // draw the colour bar with 5 tick values
  Rgb8 nan_color = {128, 128, 128};  // colour of NaN pixels (no data)
  Rgb8 inf_color = {255, 255, 255};  // colour of +∞ pixels (e.g. q̂ = ∞: no finite interval)

  // True when the options are usable; otherwise writes why to `error` (if not null).
  bool IsValid(std::string* error) const;
};

// The value range a heatmap maps to the colormap's ends.
struct HeatmapRange {
  double min_value = 0.0;  // low end
  double max_value = 1.0;  // high end (> min_value; widened when all values are equal)
};

// The range used for `values` under `options` (fixed, or from the finite values).
HeatmapRange ResolveHeatmapRange(std::span<const float> values, const HeatmapOptions& options);

// An 8-bit RGB picture.
struct Rgb8Image {
  int width = 0;             // pixels per row
  int height = 0;            // rows
  std::vector<uint8_t> rgb;  // row-major, 3 bytes per pixel, RGB

  // The colour at (x, y).
  Rgb8 at(int x, int y) const {
    const size_t i = (static_cast<size_t>(y) * width + x) * 3;
    return {rgb[i], rgb[i + 1], rgb[i + 2]};
  }
};

// Colours a width × height map (row-major, one float per pixel) without decorations: pixel (x, y)
// of the result is the map's pixel. UserError when values.size() != width·height.
Rgb8Image ColorizeMap(std::span<const float> values, int width, int height,
                      const HeatmapOptions& options);

// The full picture: the coloured map at the top-left (same pixel positions as ColorizeMap), and
// to its right the colour bar with tick values and "label [units]" on a white background.
Rgb8Image RenderHeatmap(std::span<const float> values, int width, int height,
                        const HeatmapOptions& options);

// RenderHeatmap written as PNG, atomically. UserError for a bad map, invalid options, or a
// failed write (naming the path).
void WriteHeatmapPng(const std::filesystem::path& path, std::span<const float> values, int width,
                     int height, const HeatmapOptions& options);

}  // namespace plantnerf
