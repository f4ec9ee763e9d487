// The picture in the view region for the current display mode, coloured on the CPU (the maps are
// small: a held-out view is at most ~800×800) and uploaded as one texture per change.
#pragma once

#include <string>
#include <vector>

#include "core/io/heatmap.h"
#include "ui/app_state.h"

namespace plantnerf::ui {

// The two colours of the "no finite interval" stripes (q̂ = ∞): drawn instead of a heatmap so
// an infinite interval never looks like a very wide finite one.
inline constexpr Rgb8 kInfiniteStripeA = {255, 255, 255};
inline constexpr Rgb8 kInfiniteStripeB = {200, 40, 160};
// Miss-mask colours: covered pixel, missed pixel (GT outside the interval).
inline constexpr Rgb8 kCoveredColor = {40, 40, 48};
inline constexpr Rgb8 kMissedColor = {255, 64, 32};

// The coloured view and what its colour bar says.
struct ViewImage {
  Rgb8Image image;            // the view (split mode: two maps side by side with a 4 px gap)
  bool has_colorbar = false;  // a colormap was used (RGB, miss mask and ∞ stripes have none)
  Colormap colormap = Colormap::kViridis;  // the colormap used
  double min_value = 0.0;                  // colour bar low end
  double max_value = 1.0;                  // colour bar high end
  std::string label;                       // what the bar shows ("U_ep")
  std::string units;                       // units of the bar ("colour units²")
  bool has_second_range = false;           // split view: the right half has its own range
  double second_min_value = 0.0;           // split view: right half (U_ep) low end
  double second_max_value = 1.0;           // split view: right half (U_ep) high end
  std::string notice;                      // why the view is empty or striped ("" when fine)
};

// One display mode (after polyscope's quantities): its name (for --mode and exports), its label
// in the UI, and how its picture is made. A new mode is an enum value in app_state.h plus one
// entry in DisplayModes().
struct DisplayModeInfo {
  DisplayMode mode;    // the enum value
  const char* name;    // "u_ep"
  const char* label;   // "U_ep (epistemic)"
  // Fills the picture, colour bar and notice of the current (non-empty) maps of `state`.
  void (*fill)(const AppState& state, Colormap colormap, ViewImage* out);
};

// Every display mode, in enum order.
const std::vector<DisplayModeInfo>& DisplayModes();
// The entry of `mode`.
const DisplayModeInfo& DisplayModeEntry(DisplayMode mode);

// Split view: U_al (left) and U_ep (right) each get their own colour range (one shared range
// hides the smaller of the two when their magnitudes differ by orders, as after short training);
// the colour bar lists both ranges.
//
// Colours the current view of `state` in `state.mode` with `colormap`. A mode whose data is
// missing (no maps, no GT for error/miss, q̂ = ∞ for half-width/miss) gives a grey or striped
// picture of the view's size (64×48 without maps) and a notice.
ViewImage ComposeViewImage(const AppState& state, Colormap colormap = Colormap::kViridis);

}  // namespace plantnerf::ui
