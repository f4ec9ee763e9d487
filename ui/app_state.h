// The viewer's state (after polyscope / Dear ImGui: panels are pure functions of this state).
// Everything the panels show lives here, in parts: the project (folder, stages, what is
// missing), the maps (views, the current view's rgb, U_al, U_ep, U_total, depth and optional
// ground truth), the interval (α, q̂, half-width map, coverage, cached scores), the 3D scene,
// in-process training and its preview; plus the display mode, the log lines of the core's log
// sink and the image-view camera (zoom / pan).
//
// Nothing here includes GL or ImGui, so the state logic is tested without a context.
#pragma once

#include <cstdint>
#include <deque>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "core/conformal/metrics.h"
#include "core/conformal/quantile.h"
#include "core/conformal/scores.h"
#include "core/util/logging.h"
#include "ui/live_training.h"
#include "ui/preview.h"
#include "ui/scene_data.h"

namespace plantnerf::ui {

class StageRunner;

// What the view region shows.
enum class DisplayMode {
  kRgb = 0,    // mean colour ĉ
  kDepth,      // Σ w_i t_i, world units
  kUAl,        // aleatoric U_al
  kUEp,        // epistemic U_ep
  kUTotal,     // U_total = U_al + U_ep
  kHalfWidth,  // conformal interval half-width q̂·sqrt(U + ε)
  kError,      // ‖ĉ − c‖ against the ground truth (held-out views)
  kMissMask,   // pixels whose ground truth lies outside the interval
  kSplitAlEp,  // U_al | U_ep side by side, each with its own colour range
  kCount,      // not a mode: the number of modes
};
// Number of display modes (each has one entry in DisplayModes(), ui/view_image.h).
inline constexpr int kNumDisplayModes = static_cast<int>(DisplayMode::kCount);

// "rgb", "depth", "u_al", "u_ep", "u_total", "half_width", "error", "miss", "split".
std::string DisplayModeName(DisplayMode mode);
// Human-readable label for the UI ("U_ep (epistemic)", …).
std::string DisplayModeLabel(DisplayMode mode);
// Inverse of DisplayModeName; nullopt for anything else.
std::optional<DisplayMode> DisplayModeFromName(const std::string& name);

// What the view region shows: the 2D maps of a view, the 3D scene (mesh, cameras, guidance),
// or the live preview of the field being trained (from the same orbit camera as the 3D scene).
enum class ViewKind { kMaps = 0, kScene, kPreview };
// "maps", "scene", "preview".
std::string ViewKindName(ViewKind kind);
// Inverse of ViewKindName; nullopt for anything else.
std::optional<ViewKind> ViewKindFromName(const std::string& name);

// Which stages of a project exist on disk.
struct ProjectStages {
  bool poses = false;        // poses/transforms.json (or a COLMAP model in poses/)
  bool model = false;        // model/checkpoint.bin
  bool maps = false;         // maps/ with at least one view's *_u_total.tiff
  bool calibration = false;  // calibration/scores.bin (or the project's own store)
  bool mesh = false;         // mesh/plant.ply or mesh/plant.glb
  bool guidance = false;     // guidance.json
};

// One view found in the maps folder.
struct ViewEntry {
  std::string stem;      // file stem, e.g. "003_frame_0003"
  bool heldout = false;  // from maps/uncertainty.json (false when unknown)
  std::string name;      // frame name from uncertainty.json ("" when unknown)
  bool has_gt = false;   // ground truth known: <stem>_gt.{tiff,png} in maps/, or (held-out
                         // views) the dataset image of the frame
  std::filesystem::path gt_image;  // the dataset image used as ground truth (may be empty)
  int gt_downscale = 1;            // downscale of the dataset image (model/config.json "data")
};

// The maps of the current view, as float arrays of width·height (rgb/gt: ·3).
struct ViewMaps {
  int width = 0, height = 0;   // pixels
  std::vector<float> rgb;      // mean colour, interleaved RGB, linear [0, 1]
  std::vector<float> u_al;     // U_al, colour units² per channel
  std::vector<float> u_ep;     // U_ep, colour units² per channel
  std::vector<float> u_total;  // U_total, colour units² per channel
  std::vector<float> depth;    // world units (empty when the file is missing)
  std::vector<float> gt;       // ground-truth colour (empty when none)
  bool empty() const { return width == 0; }
};

// Thread-safe ring of log lines fed by the core log sink (core/util/logging.h).
class LogBuffer {
 public:
  // Keeps at most `capacity` lines (oldest dropped).
  explicit LogBuffer(size_t capacity = 500) : capacity_(capacity) {}
  // Appends "[level] message". Thread-safe.
  void Add(LogLevel level, const std::string& message);
  // A copy of the lines, oldest first. Thread-safe.
  std::vector<std::string> Lines() const;
  // A LogSink that appends to this buffer (the buffer must outlive the sink's installation).
  LogSink Sink();

 private:
  size_t capacity_;
  mutable std::mutex mutex_;
  std::deque<std::string> lines_;
};

// Zoom / pan of the view image (the image-space camera of the 2D view).
struct ViewCamera {
  float zoom = 1.0f;                 // 1: the image fits the view region
  float pan_x = 0.0f, pan_y = 0.0f;  // offset of the image centre in view-region pixels
};

// A rectangle in framebuffer pixels (y down, origin top-left).
struct ScreenRect {
  float min_x = 0, min_y = 0, max_x = 0, max_y = 0;  // corners
  bool empty() const { return max_x <= min_x || max_y <= min_y; }
};

// The conformal interval of the current view: α, the calibration, q̂(α), the half-width map
// and the view's empirical coverage (with the scores cached across α changes).
struct IntervalState {
  double alpha = 0.1;                           // miscoverage level of the α slider, (0, 1)
  conformal::ConformalQuantile quantile;        // calibration scores (n = 0: none loaded)
  double epsilon = conformal::kDefaultEpsilon;  // ε of the calibration
  conformal::UncertaintySource source = conformal::UncertaintySource::kTotal;  // U of the scores
  double q_hat = 0.0;              // q̂(α) (+∞ when too few scores)
  bool q_hat_infinite = true;      // q̂(α) = +∞ (or no calibration at all)
  std::string q_hat_text;          // what the α panel shows about q̂
  std::vector<float> half_width;   // interval half-width map of the current view
  std::vector<float> view_scores;  // current view's scores ‖ĉ−c‖/sqrt(U+ε) (needs GT)
  // The scores above sorted (their coverage curve) and what they were computed from: an α
  // change reuses them (they do not depend on α) and costs only the half-width map and a
  // binary search; a new view, U source or ε recomputes them.
  struct ScoreCache {
    uint64_t maps_revision = 0;    // the MapsPane::revision they were computed from
    int source = -1;               // the UncertaintySource they used (-1: none cached)
    double epsilon = 0.0;          // the ε they used
    std::optional<conformal::CoverageCurve> curve;  // sorted view_scores
  } score_cache;
  double coverage = -1.0;          // empirical coverage of the current view (-1: no GT)
};

// The 3D view: the project's mesh, cameras and guidance, the orbit camera, what is shown, and
// the colour bars the renderer set.
struct ScenePane {
  SceneData data;                  // mesh, cameras, guidance of the project
  OrbitCamera orbit;               // the 3D / preview camera
  SceneGeometryOptions options;    // colouring and what is shown
  int64_t revision = 0;            // bumped when the GPU geometry must be rebuilt
  ScreenRect rect;                 // where the 3D / preview picture was drawn
  bool has_colorbar = false;       // mesh colour bar (set by the renderer)
  double min_value = 0.0, max_value = 1.0;                    // its range
  double guidance_min_score = 0.0, guidance_max_score = 0.0;  // guidance arrow colour range
  std::string guidance_label = "guidance U_ep";               // its colour bar title
};

// In-process training: the run, the options of the next one, and the curves shown.
struct TrainingPane {
  LiveTraining* live = nullptr;   // in-process training (null: no controls)
  LiveTrainingOptions options;    // options of the next in-process run
  std::vector<float> curve_step, curve_loss, curve_psnr;  // model/train_log.csv (live)
};

// The live preview of the field being trained: its options and what it shows now.
struct PreviewPane {
  PreviewOptions options;  // progressive preview budget and size
  bool enabled = true;     // render the preview while training
  int level = -1;          // level shown (-1: none)
  bool complete = false;   // the pass reached full resolution
  int64_t step = 0;        // training step of the shown preview
  double ms = 0.0;         // the preview thread's last step, ms
};

// The open project: its folder, which stages exist and what is missing.
struct ProjectPane {
  std::filesystem::path root;        // the project folder (empty: none open)
  ProjectStages stages;              // which stages exist
  std::vector<std::string> missing;  // human-readable lines for missing stages
};

// The views of the maps folder and the maps of the current one.
struct MapsPane {
  std::vector<ViewEntry> views;  // views in the maps folder
  int current_view = -1;         // index into `views` (-1: none)
  ViewMaps view;                 // the current view's maps
  uint64_t revision = 0;         // incremented whenever `view` is replaced
};

// All of the viewer's state.
struct AppState {
  ProjectPane project;                          // the open project
  MapsPane maps;                                // the views and the current view's maps
  DisplayMode mode = DisplayMode::kUTotal;      // what the view shows
  IntervalState interval;                       // α, q̂ and the current view's interval
  ViewCamera camera;               // zoom / pan of the view image
  ScreenRect view_rect;            // where the view image was drawn in the last frame
  std::string status;              // last error or notice (shown in the project panel)
  LogBuffer log;                   // log panel lines
  bool show_help = true;           // help panel visible
  StageRunner* runner = nullptr;   // runs stages as child processes (null: no buttons)
  std::filesystem::path plantnerf_binary;  // the `plantnerf` CLI the run buttons call
  bool runner_was_running = false;                        // to reload the project when a stage ends
  int64_t frame = 0;                                      // frames drawn
  double last_frame_ms = 0.0;                             // CPU time of the last UI frame

  // 3D view and live training.
  ViewKind view_kind = ViewKind::kMaps;  // what the view region shows
  ScenePane scene;                       // the 3D view: data, camera, colouring
  TrainingPane training;             // in-process training and its curves
  PreviewPane preview;               // the live preview's options and what it shows
  std::string export_dir;            // export folder (default <project>/export)
};

// Snaps the orbit camera to scene camera `index` (training or held-out) and shows the 3D view;
// false when out of range.
bool SnapToSceneCamera(int index, AppState* state);

// Looks at `project` and fills state->project and state->maps.views; loads the calibration store when one
// exists (calibration/ in the project, else `calibration_dir` when not empty) and the first view
// (a held-out one with ground truth first). Never throws for missing stages: what is missing is
// listed in state->project.missing and errors go to state->status. Returns false when `project` is not a
// folder.
bool OpenProject(const std::filesystem::path& project, AppState* state,
                 const std::filesystem::path& calibration_dir = {});

// Loads view `index` of state->maps.views into state->maps.view and recomputes the interval state.
// Errors (a corrupt file) go to state->status; returns false then.
bool SelectView(int index, AppState* state);

// Sets α (clamped to [0.001, 0.999]) and recomputes q̂, the half-width map and the coverage.
void SetAlpha(double alpha, AppState* state);

// Recomputes q̂(α), q_hat_infinite, q_hat_text, the half-width map and the coverage from the
// current maps and α. Called by SetAlpha and SelectView.
void UpdateInterval(AppState* state);

// The uncertainty map the scores and intervals use (per state->interval.source): U_total, U_al or U_ep.
const std::vector<float>& IntervalUncertainty(const AppState& state);

}  // namespace plantnerf::ui
