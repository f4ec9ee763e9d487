#include "ui/panels.h"

#include <fmt/format.h>
#include <imgui.h>

#include <algorithm>
#include <cfloat>
#include <cmath>

#include "ui/project_training.h"
#include "ui/stage_runner.h"

namespace plantnerf::ui {
namespace {

constexpr ImGuiWindowFlags kFixedWindow = ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize |
                                          ImGuiWindowFlags_NoCollapse |
                                          ImGuiWindowFlags_NoSavedSettings;

// Width of the strip right of the view that holds the colour bar.
constexpr float kColorBarStrip = 150.0f;

ImU32 ToImU32(Rgb8 c) { return IM_COL32(c[0], c[1], c[2], 255); }

void StageLine(const char* name, bool present) {
  ImGui::TextColored(present ? ImVec4(0.4f, 0.9f, 0.4f, 1) : ImVec4(0.95f, 0.45f, 0.35f, 1),
                     "%s %s", present ? "[x]" : "[ ]", name);
}

}  // namespace

bool UiOptions::IsValid(std::string* error) const {
  if (!(side_panel_width > 100.0f)) {
    if (error) *error = fmt::format("side_panel_width must be > 100, got {}", side_panel_width);
    return false;
  }
  if (!(log_panel_height > 40.0f)) {
    if (error) *error = fmt::format("log_panel_height must be > 40, got {}", log_panel_height);
    return false;
  }
  return true;
}

bool ProjectPanel(AppState& state, UiOptions& /*options*/) {
  bool changed = false;
  if (!ImGui::CollapsingHeader("Project", ImGuiTreeNodeFlags_DefaultOpen)) return false;
  ImGui::TextWrapped("%s", state.project.root.empty() ? "(no project)" : state.project.root.c_str());
  StageLine("poses", state.project.stages.poses);
  ImGui::SameLine(120);
  StageLine("model", state.project.stages.model);
  ImGui::SameLine(240);
  StageLine("maps", state.project.stages.maps);
  StageLine("calibration", state.project.stages.calibration);
  ImGui::SameLine(120);
  StageLine("mesh", state.project.stages.mesh);
  ImGui::SameLine(240);
  StageLine("guidance", state.project.stages.guidance);
  for (const std::string& line : state.project.missing) ImGui::BulletText("%s", line.c_str());
  if (!state.status.empty()) {
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1.0f, 0.6f, 0.3f, 1.0f));
    ImGui::TextWrapped("%s", state.status.c_str());
    ImGui::PopStyleColor();
  }
  if (!state.maps.views.empty()) {
    const ViewEntry* cur = state.maps.current_view >= 0 ? &state.maps.views[state.maps.current_view] : nullptr;
    const std::string preview = cur ? cur->stem : std::string("(none)");
    if (ImGui::BeginCombo("camera", preview.c_str())) {
      for (size_t i = 0; i < state.maps.views.size(); ++i) {
        const ViewEntry& v = state.maps.views[i];
        const std::string label =
            fmt::format("{}{}{}", v.stem, v.heldout ? "  [held-out]" : "", v.has_gt ? " [GT]" : "");
        if (ImGui::Selectable(label.c_str(), static_cast<int>(i) == state.maps.current_view)) {
          changed |= SelectView(static_cast<int>(i), &state);
        }
      }
      ImGui::EndCombo();
    }
    ImGui::Text("view %d of %zu (%d x %d px)", state.maps.current_view + 1, state.maps.views.size(),
                state.maps.view.width, state.maps.view.height);
  }
  return changed;
}

bool StagesPanel(AppState& state, UiOptions& /*options*/) {
  if (!ImGui::CollapsingHeader("Stages and training", ImGuiTreeNodeFlags_DefaultOpen)) return false;
  bool changed = false;
  StageRunner* runner = state.runner;
  const bool running = runner && runner->running();
  if (runner && !state.project.root.empty()) {
    const std::string bin =
        state.plantnerf_binary.empty() ? std::string("plantnerf") : state.plantnerf_binary.string();
    const std::string p = "'" + state.project.root.string() + "'";
    struct Button {
      const char* label;
      std::string args;
    };
    const Button buttons[] = {
        {"Train (fast, 60 s)", "train " + p + " --preset fast --time-budget 60s"},
        {"Uncertainty", "uncertainty " + p},
        {"Mesh", "mesh " + p},
        {"Guidance", "guide " + p}};
    ImGui::BeginDisabled(running);
    for (size_t i = 0; i < 4; ++i) {
      if (i % 2 == 1) ImGui::SameLine();
      if (ImGui::Button(buttons[i].label)) {
        std::string args = buttons[i].args;
        try {  // train as the project was trained (its background above all)
          if (i == 0) args += TrainDataFlags(RecordedTrainStageOptions(state.project.root));
          runner->Start(buttons[i].label, "'" + bin + "' " + args);
        } catch (const std::exception& e) {
          state.status = e.what();
        }
      }
    }
    ImGui::EndDisabled();
    if (running) {
      ImGui::Text("running: %s", runner->label().c_str());
      ImGui::SameLine();
      if (ImGui::Button("Cancel")) runner->Cancel();
    }
  }
  // Live curve: re-read the log while a stage runs (every 30 frames) and once after it ends.
  const bool ended = state.runner_was_running && !running;
  if (!state.project.root.empty() &&
      ((running && state.frame % 30 == 0) || ended || (state.frame == 0))) {
    const TrainingCurve curve = ReadTrainingCurve(state.project.root / "model" / "train_log.csv");
    state.training.curve_step = curve.step;
    state.training.curve_loss = curve.loss;
    state.training.curve_psnr = curve.train_psnr;
  }
  if (ended) {
    const int view = state.maps.current_view;
    OpenProject(state.project.root, &state);
    if (view >= 0) SelectView(view, &state);
    changed = true;
  }
  state.runner_was_running = running;
  if (!state.training.curve_loss.empty()) {
    const float width = ImGui::GetContentRegionAvail().x;
    ImGui::PlotLines("##loss", state.training.curve_loss.data(), static_cast<int>(state.training.curve_loss.size()),
                     0, fmt::format("loss {:.4g}", state.training.curve_loss.back()).c_str(), 0.0f, FLT_MAX,
                     ImVec2(width, 50));
    ImGui::PlotLines("##psnr", state.training.curve_psnr.data(), static_cast<int>(state.training.curve_psnr.size()),
                     0, fmt::format("train PSNR {:.2f} dB", state.training.curve_psnr.back()).c_str(),
                     FLT_MAX, FLT_MAX, ImVec2(width, 50));
    ImGui::Text("step %.0f", state.training.curve_step.back());
  } else {
    ImGui::TextDisabled("no training log yet");
  }
  return changed;
}

bool DisplayPanel(AppState& state, UiOptions& options) {
  bool changed = false;
  if (!ImGui::CollapsingHeader("Display", ImGuiTreeNodeFlags_DefaultOpen)) return false;
  int mode = static_cast<int>(state.mode);
  for (int i = 0; i < kNumDisplayModes; ++i) {
    const std::string label =
        fmt::format("{}  ({})", DisplayModeLabel(static_cast<DisplayMode>(i)), i + 1);
    changed |= ImGui::RadioButton(label.c_str(), &mode, i);
  }
  state.mode = static_cast<DisplayMode>(mode);
  int cmap = static_cast<int>(options.colormap);
  const char* names[] = {"viridis", "turbo", "magma"};
  if (ImGui::Combo("colormap", &cmap, names, 3)) {
    options.colormap = static_cast<Colormap>(cmap);
    changed = true;
  }
  return changed;
}

bool AlphaPanel(AppState& state, UiOptions& /*options*/) {
  if (!ImGui::CollapsingHeader("Conformal interval", ImGuiTreeNodeFlags_DefaultOpen)) return false;
  float alpha = static_cast<float>(state.interval.alpha);
  bool changed =
      ImGui::SliderFloat("alpha", &alpha, 0.001f, 0.5f, "%.3f", ImGuiSliderFlags_Logarithmic);
  if (changed) SetAlpha(alpha, &state);
  ImGui::Text("target coverage 1 - alpha = %.1f %%", 100.0 * (1.0 - state.interval.alpha));
  if (state.interval.q_hat_infinite) {
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1.0f, 0.45f, 0.8f, 1.0f));
    ImGui::TextWrapped("%s", state.interval.q_hat_text.c_str());
    ImGui::PopStyleColor();
  } else {
    ImGui::TextWrapped("%s", state.interval.q_hat_text.c_str());
  }
  if (state.interval.coverage >= 0.0) {
    ImGui::Text("empirical coverage of this view: %.1f %%", 100.0 * state.interval.coverage);
  } else {
    ImGui::TextDisabled("empirical coverage: needs a held-out view with ground truth");
  }
  return changed;
}

bool ColorBarPanel(const ViewImage& view, AppState& state, UiOptions& options) {
  if (!view.has_colorbar || state.view_rect.empty()) return false;
  const ImVec2 size(kColorBarStrip - 16, view.has_second_range ? 280 : 240);
  ImGui::SetNextWindowPos(ImVec2(ImGui::GetIO().DisplaySize.x - kColorBarStrip + 10, 12),
                          ImGuiCond_Always);
  ImGui::SetNextWindowSize(size, ImGuiCond_Always);
  ImGui::SetNextWindowBgAlpha(0.8f);
  ImGui::Begin("Colour bar", nullptr, kFixedWindow | ImGuiWindowFlags_NoTitleBar);
  ImGui::TextUnformatted(view.label.c_str());
  ImGui::TextWrapped("[%s]", view.units.c_str());  // "colour units² per channel" is wider than the strip
  if (view.has_second_range) {
    ImGui::Text("%.3g | %.3g", view.max_value, view.second_max_value);
  } else {
    ImGui::Text("%.3g", view.max_value);
  }
  ImDrawList* draw = ImGui::GetWindowDrawList();
  const ImVec2 p = ImGui::GetCursorScreenPos();
  const float bar_h = 140.0f, bar_w = 22.0f;
  const auto& table = ColormapTable(view.colormap);
  for (int i = 0; i < 64; ++i) {
    const float y0 = p.y + bar_h * i / 64.0f, y1 = p.y + bar_h * (i + 1) / 64.0f;
    const Rgb8 c = table[255 - i * 4];
    draw->AddRectFilled(ImVec2(p.x, y0), ImVec2(p.x + bar_w, y1 + 0.5f), ToImU32(c));
  }
  ImGui::Dummy(ImVec2(bar_w, bar_h));
  if (view.has_second_range) {
    ImGui::Text("%.3g | %.3g", view.min_value, view.second_min_value);
    ImGui::TextDisabled("own range per half");
  } else {
    ImGui::Text("%.3g", view.min_value);
  }
  ImGui::End();
  (void)options;
  return false;
}

bool LogPanel(AppState& state, UiOptions& options) {
  if (!options.show_log) return false;
  const ImVec2 display = ImGui::GetIO().DisplaySize;
  ImGui::SetNextWindowPos(ImVec2(options.side_panel_width, display.y - options.log_panel_height),
                          ImGuiCond_Always);
  ImGui::SetNextWindowSize(ImVec2(display.x - options.side_panel_width, options.log_panel_height),
                           ImGuiCond_Always);
  ImGui::Begin("Log", nullptr, kFixedWindow);
  for (const std::string& line : state.log.Lines()) ImGui::TextUnformatted(line.c_str());
  if (ImGui::GetScrollY() >= ImGui::GetScrollMaxY()) ImGui::SetScrollHereY(1.0f);
  ImGui::End();
  return false;
}

bool HelpPanel(AppState& state, UiOptions& /*options*/) {
  if (!ImGui::CollapsingHeader("Help", state.show_help ? ImGuiTreeNodeFlags_DefaultOpen : 0)) {
    return false;
  }
  ImGui::BulletText("1-9: display mode;  Left/Right: previous/next camera");
  ImGui::BulletText("[ / ]: alpha -/+ 0.01;  H: help;  R: reset zoom/pan");
  ImGui::BulletText("wheel over the view: zoom;  left drag: pan");
  ImGui::BulletText("V: maps / 3D scene / live preview;  C: mesh colouring");
  ImGui::BulletText("3D: left drag orbit, right/middle or shift+left drag pan, wheel zoom");
  ImGui::BulletText("F: frame the plant;  PageUp/PageDown: snap to prev/next camera");
  ImGui::BulletText("T: start / pause / resume in-process training;  Esc: stop it");
  ImGui::Text("frame %lld, %.1f ms", static_cast<long long>(state.frame), state.last_frame_ms);
  return false;
}

bool ViewRegion(const ViewImage& view, const ViewTexture& texture, AppState& state,
                UiOptions& options) {
  ImGuiIO& io = ImGui::GetIO();
  const float x0 = options.side_panel_width, y0 = 0.0f;
  const float x1 = io.DisplaySize.x - kColorBarStrip;  // the colour bar lives right of the view
  const float y1 = io.DisplaySize.y - (options.show_log ? options.log_panel_height : 0.0f);
  ImDrawList* draw = ImGui::GetBackgroundDrawList();
  draw->AddRectFilled(ImVec2(x0, y0), ImVec2(x1, y1), IM_COL32(30, 30, 34, 255));
  bool changed = false;
  // Zoom / pan only when the mouse is over the view, not over a panel.
  if (!io.WantCaptureMouse && io.MousePos.x >= x0 && io.MousePos.x < x1 && io.MousePos.y >= y0 &&
      io.MousePos.y < y1) {
    if (io.MouseWheel != 0.0f) {
      state.camera.zoom =
          std::clamp(state.camera.zoom * std::pow(1.1f, io.MouseWheel), 0.1f, 40.0f);
      changed = true;
    }
    if (ImGui::IsMouseDragging(ImGuiMouseButton_Left)) {
      state.camera.pan_x += io.MouseDelta.x;
      state.camera.pan_y += io.MouseDelta.y;
    }
  }
  if (texture.texture == 0 || texture.width == 0) {
    state.view_rect = {};
    return changed;
  }
  const float margin = 12.0f;
  const float avail_w = x1 - x0 - 2 * margin, avail_h = y1 - y0 - 2 * margin;
  const float fit = std::min(avail_w / texture.width, avail_h / texture.height) * state.camera.zoom;
  const float w = texture.width * fit, h = texture.height * fit;
  const float cx = 0.5f * (x0 + x1) + state.camera.pan_x;
  const float cy = 0.5f * (y0 + y1) + state.camera.pan_y;
  state.view_rect = {cx - 0.5f * w, cy - 0.5f * h, cx + 0.5f * w, cy + 0.5f * h};
  draw->PushClipRect(ImVec2(x0, y0), ImVec2(x1, y1), true);
  draw->AddImage(reinterpret_cast<ImTextureID>(texture.texture),
                 ImVec2(state.view_rect.min_x, state.view_rect.min_y),
                 ImVec2(state.view_rect.max_x, state.view_rect.max_y));
  draw->PopClipRect();
  if (!view.notice.empty()) {
    const ImVec2 pos(x0 + margin, y0 + margin);
    const ImVec2 text = ImGui::CalcTextSize(view.notice.c_str());
    draw->AddRectFilled(pos, ImVec2(pos.x + text.x + 12, pos.y + text.y + 8),
                        IM_COL32(0, 0, 0, 200), 4.0f);
    draw->AddText(ImVec2(pos.x + 6, pos.y + 4), IM_COL32(255, 220, 120, 255), view.notice.c_str());
  }
  return changed;
}

// V, C, F, PageUp/PageDown, T, Esc (ui/scene_panels.cc).
bool HandleSceneShortcuts(AppState& state);

bool HandleShortcuts(AppState& state, UiOptions& /*options*/) {
  ImGuiIO& io = ImGui::GetIO();
  if (io.WantCaptureKeyboard) return false;
  bool changed = false;
  for (int i = 0; i < kNumDisplayModes; ++i) {
    if (ImGui::IsKeyPressed('1' + i, false)) {
      state.mode = static_cast<DisplayMode>(i);
      changed = true;
    }
  }
  const int n = static_cast<int>(state.maps.views.size());
  if (n > 0 && ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_RightArrow))) {
    changed |= SelectView((state.maps.current_view + 1) % n, &state);
  }
  if (n > 0 && ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_LeftArrow))) {
    changed |= SelectView((state.maps.current_view + n - 1) % n, &state);
  }
  if (ImGui::IsKeyPressed('[')) {
    SetAlpha(state.interval.alpha - 0.01, &state);
    changed = true;
  }
  if (ImGui::IsKeyPressed(']')) {
    SetAlpha(state.interval.alpha + 0.01, &state);
    changed = true;
  }
  if (ImGui::IsKeyPressed('H', false)) state.show_help = !state.show_help;
  changed |= HandleSceneShortcuts(state);
  if (ImGui::IsKeyPressed('R', false)) {
    state.camera = {};
    changed = true;
  }
  return changed;
}

bool DrawUi(const ViewImage& view, const ViewTexture& texture, AppState& state,
            UiOptions& options) {
  return DrawUi(view, texture, ViewTexture(), state, options);
}

bool DrawUi(const ViewImage& view, const ViewTexture& texture, const ViewTexture& scene_texture,
            AppState& state, UiOptions& options) {
  bool changed = HandleShortcuts(state, options);
  const ImVec2 display = ImGui::GetIO().DisplaySize;
  ImGui::SetNextWindowPos(ImVec2(0, 0), ImGuiCond_Always);
  ImGui::SetNextWindowSize(ImVec2(options.side_panel_width, display.y), ImGuiCond_Always);
  ImGui::Begin("UA-PlantNeRF viewer", nullptr, kFixedWindow);
  const bool maps = state.view_kind == ViewKind::kMaps;
  // Sections open at start for what the view shows (the user opens the others).
  changed |= ProjectPanel(state, options);
  ImGui::SetNextItemOpen(!maps, ImGuiCond_Once);
  changed |= SceneViewPanel(state, options);
  ImGui::SetNextItemOpen(state.view_kind == ViewKind::kPreview, ImGuiCond_Once);
  changed |= LiveTrainingPanel(state, options);
  ImGui::SetNextItemOpen(maps, ImGuiCond_Once);
  changed |= DisplayPanel(state, options);
  ImGui::SetNextItemOpen(maps, ImGuiCond_Once);
  changed |= AlphaPanel(state, options);
  ImGui::SetNextItemOpen(false, ImGuiCond_Once);
  changed |= StagesPanel(state, options);
  ImGui::SetNextItemOpen(false, ImGuiCond_Once);
  changed |= ExportPanel(state, options, view);
  changed |= HelpPanel(state, options);
  ImGui::End();
  if (maps) {
    changed |= ViewRegion(view, texture, state, options);
    changed |= ColorBarPanel(view, state, options);
  } else {
    changed |= SceneRegion(scene_texture, state, options);
    changed |= SceneColorBarPanel(state, options);
  }
  changed |= LogPanel(state, options);
  ++state.frame;
  return changed;
}

}  // namespace plantnerf::ui
