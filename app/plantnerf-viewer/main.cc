// plantnerf-viewer: the GUI (GLFW window + Dear ImGui) and its headless screenshot mode.
//
//   plantnerf-viewer [--project P] [--calibration CAL]
//   plantnerf-viewer --headless --project P --mode u_ep --alpha 0.1 --screenshot out.png
//                    [--backend osmesa|egl] [--width 1280 --height 800]
//   plantnerf-viewer --project P --frames 3 --exit        (window smoke test, e.g. xvfb-run)
//   plantnerf-viewer --headless --project P --show scene --color ep --screenshot mesh.png
//   plantnerf-viewer --headless --project P --show preview --train --train-budget 60
//                    --frames 100000 --fps 30 --screenshot training.png
//   plantnerf-viewer --headless --project P --bench-train 60   (acceptance 2: frame times with
//                    training in the background vs training alone, one command)
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include "core/pipeline/train_stage.h"
#include "core/util/check.h"
#include "core/util/logging.h"
#include "render/context.h"
#include "ui/app_state.h"
#include "ui/stage_runner.h"
#include "ui/timed_frames.h"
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
  std::string view_kind = "maps";
  std::string color = "ep";
  int snap = -1;
  bool train = false;
  std::string train_preset;  // "": the project's
  double train_budget = 0.0;
  int64_t train_iters = 0;
  int train_threads = 0;
  int train_nice = 5;
  bool train_write = true;
  bool train_final_eval = true;
  bool train_resume = false;
  std::string train_background;  // "": the project's
  double preview_budget_ms = 8.0;
  double fps = 0.0;
  double bench_train = 0.0;
  std::string frame_log;  // "": none
  double zoom = 1.0;
};

ui::LiveTrainingOptions TrainOptionsFromArgs(const Args& args) {
  ui::LiveTrainingOptions o;
  o.preset = args.train_preset;
  o.time_budget_s = args.train_budget;
  o.iterations = args.train_iters;
  o.threads = args.train_threads;
  o.nice = args.train_nice;
  o.write_outputs = args.train_write;
  o.final_image_eval = args.train_final_eval;
  o.resume = args.train_resume;
  if (!args.train_background.empty()) {
    o.background = pipeline::ParseBackground(args.train_background, "--train-background");
  }
  std::string error;
  if (!o.IsValid(&error)) throw UserError("--train-*", error);
  return o;
}

// Waits until the run has left the loading phase (or ended).
void WaitForTrainingStart(const ui::LiveTraining& live) {
  while (live.running() && live.Stats().loading) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

double StepsPerSecond(const ui::LiveTrainingStats& st) {
  return st.run_iterations_per_second > 0 ? st.run_iterations_per_second
         : st.elapsed_s > 0               ? st.step / st.elapsed_s
                                          : 0.0;
}

// Acceptance 2 in one command: the same in-process run (same options, same budget) once without
// UI frames and once with the viewer drawing frames (preview on, paced at --fps).
void BenchTraining(const Args& args, const ui::TimedFramesOptions& fo, ui::UiRenderer& renderer,
                   ui::AppState& state, ui::UiOptions& options, ui::LiveTraining& live) {
  ui::LiveTrainingOptions o = state.training.options;
  o.time_budget_s = args.bench_train;
  o.write_outputs = false;
  o.final_image_eval = false;
  std::string error;
  if (!live.Start(state.project.root, o, &error)) throw UserError("--bench-train", error);
  live.Wait();
  const ui::LiveTrainingStats alone = live.Stats();
  if (state.view_kind == ui::ViewKind::kMaps) state.view_kind = ui::ViewKind::kPreview;
  if (!live.Start(state.project.root, o, &error)) throw UserError("--bench-train", error);
  WaitForTrainingStart(live);
  const ui::FrameTimeStats stats =
      ui::RenderTimedFrames(renderer, state, options, fo, [&](int) { return live.running(); });
  live.Wait();
  const ui::LiveTrainingStats with_ui = live.Stats();
  if (!args.frame_log.empty()) stats.WriteCsv(args.frame_log);
  std::printf("%s", stats.Report(fmt::format("viewer ({} view, preview {} ms/frame, {} fps cap) "
                                             "with training",
                                             ui::ViewKindName(state.view_kind),
                                             args.preview_budget_ms, args.fps))
                        .c_str());
  std::printf("training alone: %lld steps in %.1f s = %.2f it/s\n",
              static_cast<long long>(alone.step), alone.elapsed_s, StepsPerSecond(alone));
  std::printf("training with the viewer: %lld steps in %.1f s = %.2f it/s (%.0f %% of alone)\n",
              static_cast<long long>(with_ui.step), with_ui.elapsed_s, StepsPerSecond(with_ui),
              StepsPerSecond(alone) > 0 ? 100.0 * StepsPerSecond(with_ui) / StepsPerSecond(alone)
                                        : 0.0);
  if (!alone.message.empty()) std::printf("alone: %s\n", alone.message.c_str());
}

// The screenshot / --frames / --train frames. At least 3 frames so ImGui's auto-sized items settle
// (the first frame lays out); with --frames N, N frames with their times (α nudged every frame so
// the maps view is recoloured). With --train, the frames stop early when the run ends (the last
// one is drawn after it ended, so the screenshot shows the final curves).
void HeadlessFrames(const Args& args, const ui::TimedFramesOptions& fo, ui::UiRenderer& renderer,
                    ui::AppState& state, ui::UiOptions& options, ui::LiveTraining& live) {
  if (args.train) {
    std::string error;
    if (!live.Start(state.project.root, state.training.options, &error)) throw UserError("--train", error);
    WaitForTrainingStart(live);
  }
  const int frames = std::max(3, args.frames);
  bool ended = false;  // the run had ended before the last frame
  const ui::FrameTimeStats stats =
      ui::RenderTimedFrames(renderer, state, options, fo, [&](int i) {
        if (i >= frames || ended) return false;
        if (args.frames > 0 && state.view_kind == ui::ViewKind::kMaps) {
          ui::SetAlpha(args.alpha + 0.001 * (i % 2), &state);
        }
        ended = args.train && !live.running();
        return true;
      });
  if (args.train) live.Stop(), live.Wait();
  // The preview renders on its own thread: before the screenshot, let it finish the pass (with
  // the final snapshot after a run) with a larger budget per frame, since nothing competes now.
  if (state.view_kind == ui::ViewKind::kPreview && state.preview.enabled) {
    state.preview.options.budget_ms = std::max(state.preview.options.budget_ms, 200.0);
    const auto c0 = std::chrono::steady_clock::now();
    const int64_t last_step = args.train ? live.Stats().step : -1;
    while (std::chrono::steady_clock::now() - c0 < std::chrono::seconds(120)) {
      renderer.RenderOffscreen(state, options, args.width, args.height);
      if (!renderer.WaitForPreview()) break;  // nothing to preview (no model)
      if (state.preview.complete && (last_step < 0 || state.preview.step == last_step)) break;
    }
    state.preview.options.budget_ms = args.preview_budget_ms;
    renderer.RenderOffscreen(state, options, args.width, args.height);
  }
  if (args.train) {
    const ui::LiveTrainingStats st = live.Stats();
    std::printf("training: %lld steps in %.1f s = %.2f it/s\n", static_cast<long long>(st.step),
                st.elapsed_s, StepsPerSecond(st));
    if (!st.message.empty()) std::printf("%s\n", st.message.c_str());
  }
  if (!args.frame_log.empty()) stats.WriteCsv(args.frame_log);
  if (args.frames > 0) {
    std::printf("%s", stats.Report(fmt::format("viewer {}x{}", args.width, args.height)).c_str());
  }
}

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
    LogInfo("viewer: opened {} ({} views)", args.project, state.maps.views.size());
  }
  if (args.view >= 0) ui::SelectView(args.view, &state);
  state.mode = *mode;
  ui::SetAlpha(args.alpha, &state);
  ui::UiOptions options;
  const auto kind = ui::ViewKindFromName(args.view_kind);
  if (!kind) throw UserError("--show", "unknown view", args.view_kind, "maps, scene or preview");
  state.view_kind = *kind;
  if (!ui::MeshColoringFromName(args.color, &state.scene.options.coloring)) {
    throw UserError("--color", "unknown mesh colouring", args.color, "al, ep, total or color");
  }
  if (args.snap >= 0 && !ui::SnapToSceneCamera(args.snap, &state)) {
    throw UserError("--snap", "no such camera", std::to_string(args.snap),
                    fmt::format("0 … {}", static_cast<int>(state.scene.data.cameras.size()) - 1));
  }
  state.view_kind = *kind;  // snapping switches maps to the scene; --show wins
  if (!(args.zoom > 0))
    throw UserError("--zoom", "must be positive", std::to_string(args.zoom), "> 0");
  state.scene.orbit.distance /= args.zoom;
  if (!(args.preview_budget_ms > 0)) {
    throw UserError("--preview-budget-ms", "must be positive",
                    std::to_string(args.preview_budget_ms), "> 0");
  }
  state.preview.options.budget_ms = args.preview_budget_ms;
  ui::LiveTraining live(&state.log);
  state.training.live = &live;
  state.training.options = TrainOptionsFromArgs(args);
  if ((args.train || args.bench_train > 0) && args.project.empty()) {
    throw UserError("--train", "needs a project", "", "--project P");
  }

  // Software GL (OSMesa, or a window without a GPU) is llvmpipe, which rasterises with threads of
  // its own, one per core by default; with training on 2 cores they compete with the trainer's
  // threads and the UI thread waits for the slowest of them. 0 rasterises on the UI thread itself
  // (docs/performance.md "Viewer"); an LP_NUM_THREADS the user set is kept. No effect on a GPU.
  setenv("LP_NUM_THREADS", "0", /*overwrite=*/0);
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
    ui::TimedFramesOptions fo;
    fo.width = args.width;
    fo.height = args.height;
    fo.fps = args.fps;
    if (args.bench_train > 0) {
      BenchTraining(args, fo, renderer, state, options, live);
    } else {
      HeadlessFrames(args, fo, renderer, state, options, live);
    }
    const Rgb8Image& image = renderer.last_frame();
    if (!args.screenshot.empty()) {
      ui::SaveRgb8Png(args.screenshot, image);
      std::printf("wrote %s (%dx%d, mode %s, alpha %.3g, %s)\n", args.screenshot.c_str(),
                  image.width, image.height, args.mode.c_str(), state.interval.alpha,
                  state.interval.q_hat_text.c_str());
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
    const auto t0 = std::chrono::steady_clock::now();
    renderer.RenderWindowFrame(state, options);
    // While training runs in-process, at most 30 frames a second: the trainer keeps the CPU.
    if (live.running()) ui::PaceFrame(t0, args.fps > 0 ? args.fps : 30.0);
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
  app.add_option("--show", args.view_kind,
                 "What the view region shows: maps, scene (3D) or preview");
  app.add_option("--color", args.color, "3D mesh colouring: al, ep, total or color");
  app.add_option("--zoom", args.zoom, "3D / preview: move the orbit camera this many times closer");
  app.add_option("--snap", args.snap,
                 "Snap the 3D / preview camera to camera K of poses/transforms.json");
  app.add_flag("--train", args.train,
               "Start in-process training at once (live preview and curves)");
  app.add_option("--train-preset", args.train_preset,
                 "In-process training preset (default: the one the project was trained with, else "
                 "fast)");
  app.add_option("--train-budget", args.train_budget,
                 "In-process training time budget, seconds (0: none)");
  app.add_option("--train-iters", args.train_iters,
                 "In-process training iterations (0: the preset's)");
  app.add_option("--train-threads", args.train_threads, "Trainer threads (0: all cores)");
  app.add_option("--train-nice", args.train_nice, "Niceness added to the training threads (0-19)");
  app.add_flag("!--no-train-write", args.train_write,
               "Do not write model/ at the end of in-process training");
  app.add_option("--train-background", args.train_background,
                 "In-process training: colour behind the scene, r,g,b in [0, 1] (default: the "
                 "project's, from project.json or the model's config, else the preset's black)");
  app.add_flag("--train-resume", args.train_resume,
               "In-process training: continue from the project's checkpoint when present");
  app.add_flag("!--no-final-eval", args.train_final_eval,
               "In-process training: skip the full render of the held-out views at the end");
  app.add_option("--preview-budget-ms", args.preview_budget_ms,
                 "Preview rendering time per frame, ms");
  app.add_option("--fps", args.fps, "Headless: start frames at most this often (0: back to back)");
  app.add_option("--bench-train", args.bench_train,
                 "Headless: train S seconds alone, then S seconds with the viewer drawing; print "
                 "frame times and both throughputs");
  app.add_option("--frame-log", args.frame_log,
                 "Headless --frames / --bench-train: write every timed frame (start on "
                 "CLOCK_MONOTONIC, each part, total; ms) to this CSV file");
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
