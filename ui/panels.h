// Dear ImGui panels of the viewer, each a pure function of (AppState&, UiOptions&) that returns
// whether it changed something (after polyscope / Dear ImGui habits). No widget state
// is copied into core; the view picture itself is drawn on the background draw list, so
// io.WantCaptureMouse tells whether the mouse is over a panel or over the view (zoom / pan).
#pragma once

#include <cstdint>
#include <string>

#include "core/io/heatmap.h"
#include "ui/app_state.h"
#include "ui/view_image.h"

namespace plantnerf::ui {

// Layout and look of the UI.
struct UiOptions {
  float side_panel_width = 380.0f;         // left panel, framebuffer pixels (> 100)
  float log_panel_height = 150.0f;         // bottom log panel, framebuffer pixels (> 40)
  Colormap colormap = Colormap::kViridis;  // colormap of the uncertainty modes
  bool show_log = true;                    // draw the log panel

  // True when the sizes are in range; otherwise writes why to `error` (if not null).
  bool IsValid(std::string* error) const;
};

// The uploaded view picture the view region draws.
struct ViewTexture {
  uintptr_t texture = 0;  // GL texture name (0: none)
  int width = 0;          // texture pixels
  int height = 0;
  float u1 = 1.0f, v1 = 1.0f;  // the picture's corner in texture coordinates (a picture in the
                               // corner of a larger texture: the preview's levels)
};

// Project panel: path, which stages exist, what is missing, the view list (snap to a held-out or
// training camera). Returns true when the view changed.
bool ProjectPanel(AppState& state, UiOptions& options);
// Stages panel: run buttons (train, uncertainty, mesh, guide) through state.runner with cancel,
// the live training curve (loss and PSNR plots from model/train_log.csv, re-read while a stage
// runs) and a project reload when a stage ends. Returns true when the project was reloaded.
bool StagesPanel(AppState& state, UiOptions& options);
// Display panel: the display modes and the colormap. Returns true when one changed.
bool DisplayPanel(AppState& state, UiOptions& options);
// α panel: the slider, q̂ (or "q̂ = ∞ …"), empirical coverage of the view. Returns true when α
// changed.
bool AlphaPanel(AppState& state, UiOptions& options);
// Colour bar with range and units of `view` (nothing when the view has no colormap).
bool ColorBarPanel(const ViewImage& view, AppState& state, UiOptions& options);
// Log panel: the lines of state.log.
bool LogPanel(AppState& state, UiOptions& options);
// Help panel: mouse and keyboard shortcuts.
bool HelpPanel(AppState& state, UiOptions& options);
// The view region (right of the side panel, above the log): the picture fitted, zoomed and
// panned by state.camera, its rectangle written to state.view_rect; the notice of `view` on
// top. Mouse wheel zooms and drag pans only when !io.WantCaptureMouse.
bool ViewRegion(const ViewImage& view, const ViewTexture& texture, AppState& state,
                UiOptions& options);
// Keyboard shortcuts (when !io.WantCaptureKeyboard): 1–9 display modes, ←/→ previous/next view,
// [ / ] α −/+ 0.01, H help, R reset the view camera. Returns true when something changed.
bool HandleShortcuts(AppState& state, UiOptions& options);

// Where the view region lies for a display of width × height framebuffer pixels (right of the
// side panel, above the log, left of the colour-bar strip).
ScreenRect ViewRegionRect(const UiOptions& options, float width, float height);
// 3D view panel: what the region shows (maps / 3D scene / live preview), the mesh colouring
// (U_al, U_ep, U_total, colour), mesh / frusta / guidance toggles, snap to any training or
// held-out camera, frame all, the top guidance bins. Returns true when something changed.
bool SceneViewPanel(AppState& state, UiOptions& options);
// In-process training panel (state.training.live): preset, time budget, start / pause / resume / stop,
// loss and PSNR plots, iterations/s, preview on/off and its budget. Returns true when a run
// started or stopped.
bool LiveTrainingPanel(AppState& state, UiOptions& options);
// Export panel: a folder field and buttons for the mesh (glb, PLY), guidance and the current
// view's maps; the result goes to the log. Returns true when something was written.
bool ExportPanel(AppState& state, UiOptions& options, const ViewImage& view);
// The view region in the 3D / preview kinds: `texture` fitted into the region (aspect kept).
// Left drag orbits, right / middle drag (or shift + left) pans, the wheel zooms, only when
// !io.WantCaptureMouse. A notice says what is missing (no mesh, no model, …).
bool SceneRegion(const ViewTexture& texture, AppState& state, UiOptions& options);
// Colour bar of the mesh colouring and of the guidance arrows (3D view only).
bool SceneColorBarPanel(AppState& state, UiOptions& options);

// DrawUi with the 3D scene / preview texture drawn when state.view_kind is not kMaps.
bool DrawUi(const ViewImage& view, const ViewTexture& texture, const ViewTexture& scene_texture,
            AppState& state, UiOptions& options);

// The whole UI of one frame (between ImGui::NewFrame and ImGui::Render): every panel above.
// Returns true when something changed that needs a new view picture.
bool DrawUi(const ViewImage& view, const ViewTexture& texture, AppState& state, UiOptions& options);

}  // namespace plantnerf::ui
