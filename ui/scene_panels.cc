// The 3D view, live-training and export panels (declared in ui/panels.h).
#include <fmt/format.h>
#include <imgui.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <exception>

#include "ui/exports.h"
#include "ui/panels.h"

namespace plantnerf::ui {
namespace {

constexpr ImGuiWindowFlags kFixedWindow = ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize |
                                          ImGuiWindowFlags_NoCollapse |
                                          ImGuiWindowFlags_NoSavedSettings;
constexpr float kColorBarStrip = 150.0f;  // as in panels.cc

ImU32 ToImU32(Rgb8 c) { return IM_COL32(c[0], c[1], c[2], 255); }

void Notice(ImDrawList* draw, ImVec2 pos, const std::string& text) {
  const ImVec2 size = ImGui::CalcTextSize(text.c_str());
  draw->AddRectFilled(pos, ImVec2(pos.x + size.x + 12, pos.y + size.y + 8), IM_COL32(0, 0, 0, 200),
                      4.0f);
  draw->AddText(ImVec2(pos.x + 6, pos.y + 4), IM_COL32(255, 220, 120, 255), text.c_str());
}

// Starts, pauses or resumes the in-process run (the T key and the panel's button).
void ToggleTraining(AppState& state) {
  if (!state.training.live || state.project.root.empty()) return;
  const LiveTrainingStats st = state.training.live->Stats();
  if (!st.running) {
    std::string error;
    if (!state.training.live->Start(state.project.root, state.training.options, &error)) {
      state.status = "training: " + error;
    } else {
      state.status.clear();
      if (state.view_kind == ViewKind::kMaps) state.view_kind = ViewKind::kPreview;
    }
  } else if (st.paused) {
    state.training.live->Resume();
  } else {
    state.training.live->Pause();
  }
}

}  // namespace

ScreenRect ViewRegionRect(const UiOptions& options, float width, float height) {
  ScreenRect r;
  r.min_x = options.side_panel_width;
  r.min_y = 0.0f;
  r.max_x = width - kColorBarStrip;
  r.max_y = height - (options.show_log ? options.log_panel_height : 0.0f);
  return r;
}

bool HandleSceneShortcuts(AppState& state) {
  bool changed = false;
  if (ImGui::IsKeyPressed('V', false)) {
    state.view_kind = static_cast<ViewKind>((static_cast<int>(state.view_kind) + 1) % 3);
    changed = true;
  }
  if (ImGui::IsKeyPressed('C', false)) {
    state.scene.options.coloring = static_cast<MeshColoring>(
        (static_cast<int>(state.scene.options.coloring) + 1) % kNumMeshColorings);
    ++state.scene.revision;
    changed = true;
  }
  if (ImGui::IsKeyPressed('F', false)) {
    state.scene.orbit.Frame(state.scene.data);
    state.scene.options.highlight_camera = -1;
    ++state.scene.revision;
    changed = true;
  }
  const int n = static_cast<int>(state.scene.data.cameras.size());
  if (n > 0 && ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_PageDown))) {
    changed |= SnapToSceneCamera((state.scene.orbit.snapped_camera + 1 + n) % n, &state);
  }
  if (n > 0 && ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_PageUp))) {
    changed |= SnapToSceneCamera((std::max(state.scene.orbit.snapped_camera, 0) - 1 + n) % n, &state);
  }
  if (ImGui::IsKeyPressed('T', false)) ToggleTraining(state);
  if (state.training.live && ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Escape), false))
    state.training.live->Stop();
  return changed;
}

bool SceneViewPanel(AppState& state, UiOptions& options) {
  if (!ImGui::CollapsingHeader("3D view")) return false;
  bool changed = false;
  int kind = static_cast<int>(state.view_kind);
  changed |= ImGui::RadioButton("maps", &kind, 0);
  ImGui::SameLine();
  changed |= ImGui::RadioButton("3D scene", &kind, 1);
  ImGui::SameLine();
  changed |= ImGui::RadioButton("live preview  (V)", &kind, 2);
  state.view_kind = static_cast<ViewKind>(kind);
  int coloring = static_cast<int>(state.scene.options.coloring);
  ImGui::TextUnformatted("mesh colour (C):");
  for (int i = 0; i < kNumMeshColorings; ++i) {
    if (i > 0) ImGui::SameLine();
    const std::string label = MeshColoringName(static_cast<MeshColoring>(i));
    if (ImGui::RadioButton(label.c_str(), &coloring, i)) {
      state.scene.options.coloring = static_cast<MeshColoring>(i);
      ++state.scene.revision;
      changed = true;
    }
  }
  bool rebuild = ImGui::Checkbox("mesh", &state.scene.options.show_mesh);
  ImGui::SameLine();
  rebuild |= ImGui::Checkbox("cameras", &state.scene.options.show_cameras);
  ImGui::SameLine();
  rebuild |= ImGui::Checkbox("guidance", &state.scene.options.show_guidance);
  if (rebuild) {
    ++state.scene.revision;
    changed = true;
  }
  const int n = static_cast<int>(state.scene.data.cameras.size());
  if (n > 0) {
    const int cur = state.scene.orbit.snapped_camera;
    const std::string preview =
        cur >= 0 && cur < n ? state.scene.data.cameras[cur].name : std::string("(free orbit)");
    if (ImGui::BeginCombo("snap to", preview.c_str())) {
      for (int i = 0; i < n; ++i) {
        const SceneCamera& c = state.scene.data.cameras[i];
        const std::string label =
            fmt::format("{:3d} {}{}", i, c.name, c.heldout ? "  [held-out]" : "");
        if (ImGui::Selectable(label.c_str(), i == cur)) changed |= SnapToSceneCamera(i, &state);
      }
      ImGui::EndCombo();
    }
  }
  if (ImGui::Button("Frame plant (F)")) {
    state.scene.orbit.Frame(state.scene.data);
    state.scene.options.highlight_camera = -1;
    ++state.scene.revision;
    changed = true;
  }
  ImGui::SameLine();
  ImGui::TextDisabled("%d cameras, %zu guidance bins", n, state.scene.data.guidance.size());
  if (!state.scene.data.guidance.empty()) {
    std::vector<const GuidanceMarker*> ranked;
    for (const auto& m : state.scene.data.guidance) ranked.push_back(&m);
    std::sort(ranked.begin(), ranked.end(),
              [](const GuidanceMarker* a, const GuidanceMarker* b) { return a->rank < b->rank; });
    for (size_t i = 0; i < std::min<size_t>(3, ranked.size()); ++i) {
      ImGui::BulletText("#%d U_ep %.3g: %s", ranked[i]->rank, ranked[i]->u_ep,
                        ranked[i]->advice.c_str());
    }
  }
  (void)options;
  return changed;
}

bool LiveTrainingPanel(AppState& state, UiOptions& /*options*/) {
  if (!ImGui::CollapsingHeader("Live training (in-process)")) return false;
  if (!state.training.live) {
    ImGui::TextDisabled("not available");
    return false;
  }
  bool changed = false;
  const LiveTrainingStats st = state.training.live->Stats();
  ImGui::BeginDisabled(st.running);
  // "(project's)": the preset the project was trained with (ui/project_training.h), else fast.
  static const char* kPresets[] = {"(project's)", "fast", "balanced", "paper"};
  int preset = 0;
  for (int i = 1; i < 4; ++i) {
    if (state.training.options.preset == kPresets[i]) preset = i;
  }
  ImGui::SetNextItemWidth(110);
  if (ImGui::Combo("preset", &preset, kPresets, 4))
    state.training.options.preset = preset == 0 ? std::string() : kPresets[preset];
  ImGui::SameLine();
  float budget = static_cast<float>(state.training.options.time_budget_s);
  ImGui::SetNextItemWidth(110);
  if (ImGui::DragFloat("budget s", &budget, 5.0f, 0.0f, 3600.0f, budget > 0 ? "%.0f" : "none")) {
    state.training.options.time_budget_s = std::max(0.0f, budget);
  }
  ImGui::EndDisabled();
  const bool has_project = !state.project.root.empty() && state.project.stages.poses;
  ImGui::BeginDisabled(!has_project && !st.running);
  const char* label = !st.running ? "Start (T)" : st.paused ? "Resume (T)" : "Pause (T)";
  if (ImGui::Button(label)) {
    ToggleTraining(state);
    changed = true;
  }
  ImGui::EndDisabled();
  ImGui::SameLine();
  ImGui::BeginDisabled(!st.running);
  if (ImGui::Button("Stop (Esc)")) {
    state.training.live->Stop();
    changed = true;
  }
  ImGui::EndDisabled();
  ImGui::SameLine();
  ImGui::Checkbox("preview", &state.preview.enabled);
  if (st.loading) ImGui::TextUnformatted("loading the dataset ...");
  if (st.step > 0 || st.running) {
    ImGui::Text("step %lld / %lld   %.1f it/s   %.0f s", static_cast<long long>(st.step),
                static_cast<long long>(st.total_steps), st.iterations_per_second, st.elapsed_s);
    if (std::isfinite(st.heldout_psnr)) ImGui::Text("held-out PSNR %.2f dB", st.heldout_psnr);
  }
  if (!st.curve_loss.empty()) {
    const float width = ImGui::GetContentRegionAvail().x;
    ImGui::PlotLines("##live_loss", st.curve_loss.data(), static_cast<int>(st.curve_loss.size()), 0,
                     fmt::format("loss {:.4g}", st.curve_loss.back()).c_str(), 0.0f, FLT_MAX,
                     ImVec2(width, 60));
    ImGui::PlotLines("##live_psnr", st.curve_psnr.data(), static_cast<int>(st.curve_psnr.size()), 0,
                     fmt::format("train PSNR {:.2f} dB", st.curve_psnr.back()).c_str(), FLT_MAX,
                     FLT_MAX, ImVec2(width, 60));
  }
  if (state.preview.level >= 0) {
    ImGui::Text("preview: level %d/%d%s, step %lld, %.1f ms last step", state.preview.level + 1,
                state.preview.options.levels, state.preview.complete ? " (done)" : "",
                static_cast<long long>(state.preview.step), state.preview.ms);
  }
  float preview_budget = static_cast<float>(state.preview.options.budget_ms);
  ImGui::SetNextItemWidth(150);
  if (ImGui::SliderFloat("preview ms/frame", &preview_budget, 1.0f, 30.0f, "%.0f")) {
    state.preview.options.budget_ms = preview_budget;
  }
  if (!st.message.empty() && !st.running) ImGui::TextWrapped("%s", st.message.c_str());
  return changed;
}

bool ExportPanel(AppState& state, UiOptions& /*options*/, const ViewImage& view) {
  if (!ImGui::CollapsingHeader("Export")) return false;
  char buffer[1024];
  const size_t n = std::min(state.export_dir.size(), sizeof(buffer) - 1);
  std::copy_n(state.export_dir.data(), n, buffer);
  buffer[n] = '\0';
  if (ImGui::InputText("folder", buffer, sizeof(buffer))) state.export_dir = buffer;
  bool wrote = false;
  auto run = [&](const char* what, auto&& fn) {
    try {
      const std::string result = fn();
      LogInfo("viewer: exported {}: {}", what, result);
      state.status = fmt::format("exported {}: {}", what, result);
      wrote = true;
    } catch (const std::exception& e) {
      LogError("viewer: export {}: {}", what, e.what());
      state.status = e.what();
    }
  };
  const std::filesystem::path dir = state.export_dir;
  ImGui::BeginDisabled(!state.scene.data.has_mesh);
  if (ImGui::Button("mesh .glb"))
    run("mesh", [&] { return ExportMesh(state.scene.data, dir, true).string(); });
  ImGui::SameLine();
  if (ImGui::Button("mesh .ply"))
    run("mesh", [&] { return ExportMesh(state.scene.data, dir, false).string(); });
  ImGui::EndDisabled();
  ImGui::SameLine();
  ImGui::BeginDisabled(!state.project.stages.guidance);
  if (ImGui::Button("guidance"))
    run("guidance", [&] { return ExportGuidance(state.project.root, dir).string(); });
  ImGui::EndDisabled();
  ImGui::SameLine();
  ImGui::BeginDisabled(state.maps.current_view < 0);
  if (ImGui::Button("maps")) {
    run("maps",
        [&] { return fmt::format("{} files in {}", ExportMaps(state, view, dir), dir.string()); });
  }
  ImGui::EndDisabled();
  return wrote;
}

bool SceneRegion(const ViewTexture& texture, AppState& state, UiOptions& options) {
  ImGuiIO& io = ImGui::GetIO();
  const ScreenRect region = ViewRegionRect(options, io.DisplaySize.x, io.DisplaySize.y);
  ImDrawList* draw = ImGui::GetBackgroundDrawList();
  // The picture has the region's aspect and covers it; the background shows only without one
  // (software GL pays for every covered pixel, so no double fill).
  if (texture.texture == 0) {
    draw->AddRectFilled(ImVec2(region.min_x, region.min_y), ImVec2(region.max_x, region.max_y),
                        IM_COL32(30, 30, 34, 255));
  }
  bool changed = false;
  const bool over = io.MousePos.x >= region.min_x && io.MousePos.x < region.max_x &&
                    io.MousePos.y >= region.min_y && io.MousePos.y < region.max_y;
  if (!io.WantCaptureMouse && over) {
    const int h = static_cast<int>(region.max_y - region.min_y);
    if (io.MouseWheel != 0.0f) {
      state.scene.orbit.Zoom(io.MouseWheel);
      changed = true;
    }
    const bool pan = ImGui::IsMouseDragging(ImGuiMouseButton_Right) ||
                     ImGui::IsMouseDragging(ImGuiMouseButton_Middle) ||
                     (io.KeyShift && ImGui::IsMouseDragging(ImGuiMouseButton_Left));
    if (pan && (io.MouseDelta.x != 0 || io.MouseDelta.y != 0)) {
      state.scene.orbit.Pan(io.MouseDelta.x, io.MouseDelta.y, h);
      changed = true;
    } else if (ImGui::IsMouseDragging(ImGuiMouseButton_Left) &&
               (io.MouseDelta.x != 0 || io.MouseDelta.y != 0)) {
      state.scene.orbit.Orbit(io.MouseDelta.x, io.MouseDelta.y);
      changed = true;
    }
    if (changed && state.scene.options.highlight_camera >= 0 && state.scene.orbit.snapped_camera < 0) {
      state.scene.options.highlight_camera = -1;
      ++state.scene.revision;
    }
  }
  state.scene.rect = {};
  if (texture.texture != 0 && texture.width > 0 && texture.height > 0) {
    const float rw = region.max_x - region.min_x, rh = region.max_y - region.min_y;
    const float fit = std::min(rw / texture.width, rh / texture.height);
    const float w = texture.width * fit, h = texture.height * fit;
    const float cx = 0.5f * (region.min_x + region.max_x),
                cy = 0.5f * (region.min_y + region.max_y);
    state.scene.rect = {cx - 0.5f * w, cy - 0.5f * h, cx + 0.5f * w, cy + 0.5f * h};
    draw->AddImage(reinterpret_cast<ImTextureID>(texture.texture),
                   ImVec2(state.scene.rect.min_x, state.scene.rect.min_y),
                   ImVec2(state.scene.rect.max_x, state.scene.rect.max_y), ImVec2(0, 0),
                   ImVec2(texture.u1, texture.v1));
  }
  std::string notice;
  const ImVec2 pos(region.min_x + 12, region.min_y + 12);
  if (state.view_kind == ViewKind::kScene) {
    std::vector<std::string> parts = state.scene.data.missing;
    for (const auto& e : state.scene.data.errors) parts.push_back(e);
    for (size_t i = 0; i < parts.size(); ++i) notice += (i ? "; " : "") + parts[i];
  } else if (state.preview.level < 0) {
    const bool live = state.training.live && state.training.live->running();
    notice = live                 ? "live preview: waiting for the first snapshot"
             : state.project.stages.model ? "live preview of the trained model"
                                  : "live preview: start training (T) or train the project first";
  } else {
    notice = fmt::format("live preview, step {}, {}", state.preview.step,
                         state.preview.complete
                             ? "full resolution"
                             : fmt::format("refining (level {}/{})", state.preview.level + 1,
                                           state.preview.options.levels));
  }
  if (!notice.empty()) Notice(draw, pos, notice);
  return changed;
}

bool SceneColorBarPanel(AppState& state, UiOptions& /*options*/) {
  if (state.view_kind != ViewKind::kScene) return false;
  const bool guidance = state.scene.options.show_guidance && !state.scene.data.guidance.empty();
  if (!state.scene.has_colorbar && !guidance) return false;
  ImGui::SetNextWindowPos(ImVec2(ImGui::GetIO().DisplaySize.x - kColorBarStrip + 10, 12),
                          ImGuiCond_Always);
  ImGui::SetNextWindowSize(
      ImVec2(kColorBarStrip - 16, guidance && state.scene.has_colorbar ? 470 : 240),
      ImGuiCond_Always);
  ImGui::SetNextWindowBgAlpha(0.8f);
  ImGui::Begin("Scene colour bar", nullptr, kFixedWindow | ImGuiWindowFlags_NoTitleBar);
  auto bar = [&](const char* title, const char* units, Colormap cmap, double lo, double hi,
                 double t0) {
    ImGui::TextUnformatted(title);
    ImGui::Text("[%s]", units);
    ImGui::Text("%.3g", hi);
    ImDrawList* draw = ImGui::GetWindowDrawList();
    const ImVec2 p = ImGui::GetCursorScreenPos();
    const float bar_h = 140.0f, bar_w = 22.0f;
    for (int i = 0; i < 64; ++i) {
      const float y0 = p.y + bar_h * i / 64.0f, y1 = p.y + bar_h * (i + 1) / 64.0f;
      const double t = t0 + (1.0 - t0) * (1.0 - i / 63.0);
      draw->AddRectFilled(ImVec2(p.x, y0), ImVec2(p.x + bar_w, y1 + 0.5f),
                          ToImU32(ColormapColor(cmap, t)));
    }
    ImGui::Dummy(ImVec2(bar_w, bar_h));
    ImGui::Text("%.3g", lo);
  };
  if (state.scene.has_colorbar) {
    bar(MeshColoringLabel(state.scene.options.coloring).c_str(), "colour units² per channel",
        state.scene.options.colormap, state.scene.min_value, state.scene.max_value, 0.0);
  }
  if (guidance) {
    if (state.scene.has_colorbar) ImGui::Separator();
    bar(state.scene.guidance_label.c_str(), "arrows", Colormap::kMagma, state.scene.guidance_min_score,
        state.scene.guidance_max_score, 0.2);
  }
  ImGui::End();
  return false;
}

}  // namespace plantnerf::ui
