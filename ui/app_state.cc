#include "ui/app_state.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <exception>

#include "core/conformal/calibration_store.h"
#include "core/conformal/interval.h"
#include "core/conformal/metrics.h"
#include "core/io/image.h"
#include "core/project/project_files.h"
#include "ui/view_image.h"
#include "core/util/json.h"

namespace plantnerf::ui {
namespace fs = std::filesystem;

namespace {

bool Exists(const fs::path& p) {
  std::error_code ec;
  return fs::exists(p, ec);
}

// UserError unless `image` is width × height.
void RequireSize(const fs::path& path, const Image& image, int width, int height) {
  if (image.width != width || image.height != height) {
    throw UserError(path.string(), "map size differs from the view's other maps",
                    fmt::format("{}x{}", image.width, image.height),
                    fmt::format("{}x{}", width, height));
  }
}

// Loads a single-channel float map of the expected size; empty when the file is missing.
std::vector<float> LoadScalarMap(const fs::path& path, int* width, int* height) {
  if (!Exists(path)) return {};
  const Image image = LoadImage(path);
  if (*width == 0) {
    *width = image.width;
    *height = image.height;
  }
  RequireSize(path, image, *width, *height);
  std::vector<float> out(static_cast<size_t>(image.width) * image.height);
  for (size_t i = 0; i < out.size(); ++i) out[i] = image.pixels[i * image.channels];
  return out;
}

std::vector<float> LoadRgbMap(const fs::path& path, int* width, int* height) {
  if (!Exists(path)) return {};
  const Image image = LoadImage(path);
  if (*width == 0) {
    *width = image.width;
    *height = image.height;
  }
  RequireSize(path, image, *width, *height);
  std::vector<float> out(static_cast<size_t>(image.width) * image.height * 3);
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      const auto c = image.rgb(x, y);
      const size_t i = (static_cast<size_t>(y) * image.width + x) * 3;
      out[i] = c[0];
      out[i + 1] = c[1];
      out[i + 2] = c[2];
    }
  }
  return out;
}

fs::path GtPath(const fs::path& maps_dir, const std::string& stem) {
  for (const char* ext : {"_gt.tiff", "_gt.tif", "_gt.png"}) {
    const fs::path p = maps_dir / (stem + ext);
    if (Exists(p)) return p;
  }
  return {};
}

// Fills gt_image of held-out views without a <stem>_gt map from the project's photographs
// (project::GroundTruthFinder: the same rules as eval).
void FindDatasetGroundTruth(const fs::path& project, std::vector<ViewEntry>* views) {
  project::GroundTruthFinder finder{project::ProjectLayout(project)};
  for (ViewEntry& v : *views) {
    if (!v.heldout || v.has_gt || v.name.empty()) continue;
    try {
      if (const auto truth = finder.Find(v.name)) {
        v.gt_image = truth->path;
        v.gt_downscale = truth->downscale;
        v.has_gt = true;
      }
    } catch (const std::exception& e) {
      LogWarning("viewer: ground truth of {}: {}", v.name, e.what());
    }
  }
}

}  // namespace

std::string DisplayModeName(DisplayMode mode) { return DisplayModeEntry(mode).name; }
std::string DisplayModeLabel(DisplayMode mode) { return DisplayModeEntry(mode).label; }

std::optional<DisplayMode> DisplayModeFromName(const std::string& name) {
  for (const DisplayModeInfo& m : DisplayModes()) {
    if (name == m.name) return m.mode;
  }
  return std::nullopt;
}

void LogBuffer::Add(LogLevel level, const std::string& message) {
  std::lock_guard<std::mutex> lock(mutex_);
  lines_.push_back(fmt::format("[{}] {}", LogLevelName(level), message));
  while (lines_.size() > capacity_) lines_.pop_front();
}

std::vector<std::string> LogBuffer::Lines() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return {lines_.begin(), lines_.end()};
}

LogSink LogBuffer::Sink() {
  return [this](LogLevel level, const std::string& message) { Add(level, message); };
}

bool OpenProject(const fs::path& project, AppState* state, const fs::path& calibration_dir) {
  AppState& s = *state;
  s.project.root = project;
  s.project.stages = {};
  s.project.missing.clear();
  s.maps.views.clear();
  s.maps.current_view = -1;
  s.maps.view = {};
  ++s.maps.revision;
  s.interval.quantile = {};
  s.status.clear();
  s.scene.data = SceneData();
  ++s.scene.revision;
  std::error_code ec;
  if (!fs::is_directory(project, ec)) {
    s.status = fmt::format("{}: not a project folder", project.string());
    s.project.missing.push_back("project folder does not exist");
    UpdateInterval(state);
    return false;
  }
  const project::ProjectLayout layout(project);
  s.project.stages.poses = Exists(layout.PosesTransformsFile()) ||
                           Exists(layout.PosesDir() / "cameras.txt") ||
                           Exists(layout.PosesDir() / "cameras.bin") || Exists(project / "transforms.json");
  s.project.stages.model = Exists(layout.CheckpointFile());
  s.project.stages.mesh = Exists(layout.MeshDir() / "plant.ply") || Exists(layout.MeshDir() / "plant.glb");
  s.project.stages.guidance = Exists(layout.GuidanceFile());

  // Views: every <stem>_u_total.tiff in maps/.
  const fs::path maps_dir = layout.MapsDir();
  if (fs::is_directory(maps_dir, ec)) {
    const std::string suffix = "_u_total.tiff";
    for (const auto& entry : fs::directory_iterator(maps_dir, ec)) {
      const std::string name = entry.path().filename().string();
      if (name.size() > suffix.size() &&
          name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) {
        ViewEntry v;
        v.stem = name.substr(0, name.size() - suffix.size());
        v.has_gt = !GtPath(maps_dir, v.stem).empty();
        s.maps.views.push_back(v);
      }
    }
    std::sort(s.maps.views.begin(), s.maps.views.end(),
              [](const ViewEntry& a, const ViewEntry& b) { return a.stem < b.stem; });
    if (Exists(project::MapsIndexFileIn(maps_dir))) {
      try {
        for (const project::MapsIndexView& v : project::ReadMapsIndexIn(maps_dir).views) {
          for (auto& e : s.maps.views) {
            if (e.stem == v.stem) {
              e.heldout = v.heldout;
              e.name = v.name;
            }
          }
        }
      } catch (const std::exception& e) {
        s.status = e.what();
      }
    }
  }
  s.project.stages.maps = !s.maps.views.empty();
  FindDatasetGroundTruth(project, &s.maps.views);

  // Calibration: the project's own store, else the one given.
  fs::path cal = layout.CalibrationDir();
  if (!Exists(cal / "scores.bin") && !calibration_dir.empty()) cal = calibration_dir;
  if (Exists(cal / "scores.bin")) {
    try {
      const conformal::CalibrationStore store = conformal::LoadCalibrationStore(cal);
      s.interval.quantile = store.Quantile();
      s.interval.epsilon = store.metadata.epsilon;
      s.interval.source = store.metadata.source;
      s.project.stages.calibration = true;
      LogInfo("viewer: calibration {} ({} scores)", cal.string(), s.interval.quantile.n());
    } catch (const std::exception& e) {
      s.status = e.what();
    }
  }

  if (!s.project.stages.poses) s.project.missing.push_back("poses: run `plantnerf pose` (or synth)");
  if (!s.project.stages.model) s.project.missing.push_back("model: run `plantnerf train`");
  if (!s.project.stages.maps) s.project.missing.push_back("maps: run `plantnerf uncertainty`");
  if (!s.project.stages.calibration) s.project.missing.push_back("calibration: run `plantnerf calibrate`");
  if (!s.project.stages.mesh) s.project.missing.push_back("mesh: run `plantnerf mesh`");
  if (!s.project.stages.guidance) s.project.missing.push_back("guidance: run `plantnerf guide`");

  // 3D scene: mesh, cameras, guidance (whatever exists).
  s.scene.data = LoadSceneData(project);
  for (const std::string& e : s.scene.data.errors) LogWarning("viewer: {}", e);
  s.scene.orbit.Frame(s.scene.data);
  ++s.scene.revision;
  s.export_dir = (project / "export").string();

  // First view: a held-out one with ground truth, else the first.
  int first = s.maps.views.empty() ? -1 : 0;
  for (size_t i = 0; i < s.maps.views.size(); ++i) {
    if (s.maps.views[i].has_gt) {
      first = static_cast<int>(i);
      break;
    }
  }
  if (first >= 0) {
    SelectView(first, state);
  } else {
    UpdateInterval(state);
  }
  return true;
}

bool SelectView(int index, AppState* state) {
  AppState& s = *state;
  if (index < 0 || index >= static_cast<int>(s.maps.views.size())) return false;
  const fs::path maps_dir = project::ProjectLayout(s.project.root).MapsDir();
  const std::string& stem = s.maps.views[index].stem;
  try {
    ViewMaps m;
    m.u_total = LoadScalarMap(maps_dir / (stem + "_u_total.tiff"), &m.width, &m.height);
    m.u_al = LoadScalarMap(maps_dir / (stem + "_u_al.tiff"), &m.width, &m.height);
    m.u_ep = LoadScalarMap(maps_dir / (stem + "_u_ep.tiff"), &m.width, &m.height);
    m.depth = LoadScalarMap(maps_dir / (stem + "_depth.tiff"), &m.width, &m.height);
    m.rgb = LoadRgbMap(maps_dir / (stem + "_rgb.tiff"), &m.width, &m.height);
    const fs::path gt = GtPath(maps_dir, stem);
    if (!gt.empty()) {
      m.gt = LoadRgbMap(gt, &m.width, &m.height);
    } else if (!s.maps.views[index].gt_image.empty()) {
      const Image image = LoadImage(s.maps.views[index].gt_image, s.maps.views[index].gt_downscale);
      RequireSize(s.maps.views[index].gt_image, image, m.width, m.height);
      m.gt.resize(static_cast<size_t>(m.width) * m.height * 3);
      for (int y = 0; y < m.height; ++y) {
        for (int x = 0; x < m.width; ++x) {
          const auto c = image.rgb(x, y);
          for (int k = 0; k < 3; ++k) m.gt[(static_cast<size_t>(y) * m.width + x) * 3 + k] = c[k];
        }
      }
    }
    const size_t n = static_cast<size_t>(m.width) * m.height;
    if (m.u_al.empty()) m.u_al.assign(n, 0.0f);
    if (m.u_ep.empty()) m.u_ep.assign(n, 0.0f);
    if (m.rgb.empty()) m.rgb.assign(n * 3, 0.0f);
    s.maps.view = std::move(m);
    ++s.maps.revision;
    s.maps.current_view = index;
    s.camera = {};
  } catch (const std::exception& e) {
    s.status = fmt::format("view {}: {}", stem, e.what());
    LogWarning("viewer: {}", s.status);
    return false;
  }
  UpdateInterval(state);
  return true;
}

void SetAlpha(double alpha, AppState* state) {
  state->interval.alpha = std::clamp(alpha, 0.001, 0.999);
  UpdateInterval(state);
}

const std::vector<float>& IntervalUncertainty(const AppState& state) {
  switch (state.interval.source) {
    case conformal::UncertaintySource::kAleatoric:
      return state.maps.view.u_al;
    case conformal::UncertaintySource::kEpistemic:
      return state.maps.view.u_ep;
    default:
      return state.maps.view.u_total;
  }
}

void UpdateInterval(AppState* state) {
  const ViewMaps& maps = state->maps.view;
  IntervalState& in = state->interval;
  const int64_t n = in.quantile.n();
  in.q_hat = in.quantile.Quantile(in.alpha);
  in.q_hat_infinite = !std::isfinite(in.q_hat);
  if (n == 0) {
    in.q_hat_text = "q̂ = ∞ (no calibration loaded: run `plantnerf calibrate`)";
  } else if (in.q_hat_infinite) {
    in.q_hat_text =
        fmt::format("q̂ = ∞ (too few calibration scores for this α: n = {}, needs α ≥ {:.3g})", n,
                    in.quantile.SmallestAlphaWithFiniteQuantile());
  } else {
    in.q_hat_text = fmt::format("q̂ = {:.4g}  (n = {}, expected coverage {:.1f} %)", in.q_hat, n,
                                100.0 * in.quantile.ExpectedCoverage(in.alpha));
  }
  in.coverage = -1.0;
  if (maps.empty()) {
    in.half_width.clear();
    in.view_scores.clear();
    in.score_cache = {};
    return;
  }
  const std::vector<float>& u = IntervalUncertainty(*state);
  in.half_width.resize(u.size());
  conformal::FillHalfWidthMap(u, in.q_hat, in.epsilon, in.half_width);
  if (maps.gt.empty()) {
    in.view_scores.clear();
    in.score_cache = {};
    return;
  }
  IntervalState::ScoreCache& cache = in.score_cache;
  if (!cache.curve || cache.maps_revision != state->maps.revision ||
      cache.source != static_cast<int>(in.source) || cache.epsilon != in.epsilon) {
    in.view_scores = conformal::ComputeScores(maps.rgb, maps.gt, u, in.epsilon, "view");
    cache.curve.emplace(in.view_scores, "view scores");
    cache.maps_revision = state->maps.revision;
    cache.source = static_cast<int>(in.source);
    cache.epsilon = in.epsilon;
  }
  in.coverage = cache.curve->At(in.q_hat);
}

std::string ViewKindName(ViewKind kind) {
  switch (kind) {
    case ViewKind::kMaps:
      return "maps";
    case ViewKind::kScene:
      return "scene";
    case ViewKind::kPreview:
      return "preview";
  }
  return "?";
}

std::optional<ViewKind> ViewKindFromName(const std::string& name) {
  for (ViewKind k : {ViewKind::kMaps, ViewKind::kScene, ViewKind::kPreview}) {
    if (ViewKindName(k) == name) return k;
  }
  return std::nullopt;
}

bool SnapToSceneCamera(int index, AppState* state) {
  if (index < 0 || index >= static_cast<int>(state->scene.data.cameras.size())) return false;
  const SceneCamera& c = state->scene.data.cameras[index];
  state->scene.orbit.SnapTo(c.camera, c.cam_from_world, state->scene.data.center_in_world);
  state->scene.orbit.snapped_camera = index;
  state->scene.options.highlight_camera = index;
  ++state->scene.revision;
  if (state->view_kind == ViewKind::kMaps) state->view_kind = ViewKind::kScene;
  return true;
}

}  // namespace plantnerf::ui
