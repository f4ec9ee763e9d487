// plantnerf-viewer: the GUI (GLFW window + Dear ImGui) and its headless screenshot mode.
//
//   plantnerf-viewer [--project P] [--calibration CAL]
//   plantnerf-viewer --headless --project P --mode u_ep --alpha 0.1 --screenshot out.png
//                    [--backend osmesa|egl] [--width 1280 --height 800]
//   plantnerf-viewer --project P --frames 3 --exit        (window smoke test, e.g. xvfb-run)
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include "core/util/check.h"
#include "core/util/logging.h"
#include "render/context.h"
#include "ui/app_state.h"
#include "ui/stage_runner.h"
#include "ui/ui_renderer.h"

namespace {

using namespace plantnerf;

struct Args {
  std::string project;
  std::string calibration;
  bool headless = false;
  std::string mode = "u_total";
  double alpha = 0.1;
  std::string screenshot;
  std::string backend = "osmesa";
  int width = 1280;
  int height = 800;
  int frames = 0;
  bool exit_after = false;
  int view = -1;
};

int Run(const Args& args) {
  ui::AppState state;
  ScopedLogSink sink(state.log.Sink());
  ui::StageRunner runner(&state.log);
  state.runner = &runner;
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) state.plantnerf_binary = self.parent_path() / "plantnerf";
  const auto mode = ui::DisplayModeFromName(args.mode);
  if (!mode) {
    throw UserError("--mode", "unknown display mode", args.mode,
                    "rgb, depth, u_al, u_ep, u_total, half_width, error, miss or split");
  }
  if (!args.project.empty()) {
    ui::OpenProject(args.project, &state, args.calibration);
    LogInfo("viewer: opened {} ({} views)", args.project, state.views.size());
  }
  if (args.view >= 0) ui::SelectView(args.view, &state);
  state.mode = *mode;
  ui::SetAlpha(args.alpha, &state);
  ui::UiOptions options;

  render::ContextOptions co;
  co.width = args.width;
  co.height = args.height;
  if (args.headless) {
    const auto backend = render::BackendFromName(args.backend);
    if (!backend || *backend == render::Backend::kGlfw) {
      throw UserError("--backend", "not a headless backend", args.backend, "osmesa, egl or auto");
    }
    co.backend = *backend;
    auto context = render::CreateContext(co);
    ui::UiRenderer renderer(context.get());
    Rgb8Image image;
    // At least 3 frames so ImGui's auto-sized items settle (the first frame lays out); with
    // --frames N, N frames with their times (α nudged every frame so the view is recoloured).
    const int frames = std::max(3, args.frames);
    double sum_ms = 0.0, max_ms = 0.0;
    for (int i = 0; i < frames; ++i) {
      if (args.frames > 0) ui::SetAlpha(args.alpha + 0.001 * (i % 2), &state);
      const auto t0 = std::chrono::steady_clock::now();
      image = renderer.RenderOffscreen(state, options, args.width, args.height);
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      if (i > 0) {
        sum_ms += ms;
        max_ms = std::max(max_ms, ms);
      }
    }
    if (args.frames > 0) {
      std::printf(
          "viewer: %d frames %dx%d, frame time (incl. read-back) mean %.1f ms, max %.1f ms\n",
          frames, args.width, args.height, sum_ms / (frames - 1), max_ms);
    }
    if (!args.screenshot.empty()) {
      ui::SaveRgb8Png(args.screenshot, image);
      std::printf("wrote %s (%dx%d, mode %s, alpha %.3g, %s)\n", args.screenshot.c_str(),
                  image.width, image.height, args.mode.c_str(), state.alpha,
                  state.q_hat_text.c_str());
    }
    return 0;
  }
  co.backend = render::Backend::kGlfw;
  co.visible = true;
  co.title = args.project.empty() ? "UA-PlantNeRF viewer" : "UA-PlantNeRF viewer: " + args.project;
  auto context = render::CreateContext(co);
  ui::UiRenderer renderer(context.get());
  int frame = 0;
  while (!glfwWindowShouldClose(context->glfw_window())) {
    renderer.RenderWindowFrame(state, options);
    ++frame;
    if (args.exit_after && frame >= args.frames) break;
  }
  std::printf("viewer: %d frames, last %.1f ms\n", frame, state.last_frame_ms);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"UA-PlantNeRF viewer: uncertainty heatmaps, conformal α slider, project stages"};
  Args args;
  app.add_option("--project", args.project, "Plant project folder");
  app.add_option("--calibration", args.calibration,
                 "Calibration store folder (default: <project>/calibration)");
  app.add_flag("--headless", args.headless, "Render offscreen (OSMesa / EGL), no window");
  app.add_option("--mode", args.mode,
                 "Display mode: rgb depth u_al u_ep u_total half_width error miss split");
  app.add_option("--alpha", args.alpha, "Miscoverage level α of the conformal interval");
  app.add_option("--view", args.view, "View index in the maps folder (default: first held-out)");
  app.add_option("--screenshot", args.screenshot, "Headless: PNG to write");
  app.add_option("--backend", args.backend, "Headless backend: osmesa, egl or auto");
  app.add_option("--width", args.width, "Frame width in pixels");
  app.add_option("--height", args.height, "Frame height in pixels");
  app.add_option("--frames", args.frames,
                 "Window: frames to draw before --exit; headless: frames to time");
  app.add_flag("--exit", args.exit_after, "Window: exit after --frames frames (smoke test)");
  CLI11_PARSE(app, argc, argv);
  try {
    return Run(args);
  } catch (const UserError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "internal error: %s\n", e.what());
    return 1;
  }
}
