#include "ui/preview.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "core/geometry/ray.h"
#include "core/model/ray_renderer.h"

namespace plantnerf::ui {

bool PreviewOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (!(budget_ms > 0)) return fail(fmt::format("budget_ms must be > 0, got {}", budget_ms));
  if (max_width < 16) return fail(fmt::format("max_width must be >= 16, got {}", max_width));
  if (chunk_rays < 1) return fail(fmt::format("chunk_rays must be >= 1, got {}", chunk_rays));
  if (levels < 1 || levels > 6)
    return fail(fmt::format("levels must be in [1, 6], got {}", levels));
  return true;
}

void ProgressivePreview::Reset() {
  pose_key_.clear();
  snapshot_.reset();
  snapshot_version_ = 0;
  complete_ = false;
}

void ProgressivePreview::StartLevel(int level, const PreviewOptions& options) {
  level_ = level;
  const int shift = options.levels - 1 - level;
  const double final_scale = std::min(1.0, static_cast<double>(options.max_width) / camera_.width);
  const double scale = final_scale / (1 << shift);
  level_w_ = std::max(2, static_cast<int>(std::lround(camera_.width * scale)));
  level_h_ = std::max(2, static_cast<int>(std::lround(camera_.height * scale)));
  next_pixel_ = 0;
  level_rgb_.assign(static_cast<size_t>(level_w_) * level_h_ * 3, 0.0f);
  complete_ = false;
}

bool ProgressivePreview::Step(const Camera& camera_intrinsics, const Rigid3& cam_from_world,
                              std::shared_ptr<const ModelSnapshot> snapshot,
                              const PreviewOptions& options) {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point t0 = Clock::now();
  last_rays_ = 0;
  last_ms_ = 0.0;
  if (!snapshot || camera_intrinsics.width <= 0 || camera_intrinsics.height <= 0) return false;
  const Eigen::Quaterniond& q = cam_from_world.rotation;
  const Eigen::Vector3d& t = cam_from_world.translation;
  const std::string key =
      fmt::format("{}x{} {:.6g} {:.6g} {:.6g} {:.6g} {:.6g} {:.6g} {:.6g} {:.6g}",
                  camera_intrinsics.width, camera_intrinsics.height, camera_intrinsics.fx, q.w(),
                  q.x(), q.y(), q.z(), t.x(), t.y(), t.z());
  if (key != pose_key_) {
    // The camera moved: restart from the coarsest level with the newest snapshot.
    pose_key_ = key;
    camera_ = camera_intrinsics;
    cam_from_world_ = cam_from_world;
    snapshot_ = snapshot;
    snapshot_version_ = snapshot->version;
    StartLevel(0, options);
  } else if (snapshot->version != snapshot_version_ && complete_) {
    // New parameters while resting: when the pass is complete, redo it from 1/4 with them (no
    // flash back to the coarsest level). A pass in progress finishes with its snapshot first:
    // a fast run publishes snapshots more often than a full-resolution pass takes, and restarting
    // at each one would never show the finer levels.
    snapshot_ = snapshot;
    snapshot_version_ = snapshot->version;
    StartLevel(std::min(1, options.levels - 1), options);
  }
  if (complete_) return false;
  const double budget_s = options.budget_ms * 1e-3;
  model::RenderResult result;
  bool changed = false;
  while (!complete_) {
    // Per chunk: a level finished in this call starts the next one, of another size.
    const double sx = static_cast<double>(camera_.width) / level_w_;
    const double sy = static_cast<double>(camera_.height) / level_h_;
    const int64_t total = static_cast<int64_t>(level_w_) * level_h_;
    // Chunk size from the measured cost per ray (an untrained field marches every sample of a
    // ray, a trained one a few), so a chunk never overruns the remaining budget by much.
    const double left_ms =
        options.budget_ms - std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    // The first chunk of a pass is small (the cost is unknown), later ones grow at most 2× (the
    // cost per ray changes across the picture: rays through empty space are cheap, rays into the
    // plant are not, so one estimate from cheap rows must not size a large chunk of costly ones).
    const int64_t fit = ms_per_ray_ > 0 ? static_cast<int64_t>(left_ms / ms_per_ray_) : 4;
    const int64_t m = std::min<int64_t>({static_cast<int64_t>(options.chunk_rays),
                                         std::max<int64_t>(4, std::min(fit, 2 * last_chunk_)),
                                         total - next_pixel_});
    const Clock::time_point c0 = Clock::now();
    origins_.resize(3 * m);
    directions_.resize(3 * m);
    for (int64_t k = 0; k < m; ++k) {
      const int64_t p = next_pixel_ + k;
      const int col = static_cast<int>(p % level_w_), row = static_cast<int>(p / level_w_);
      const Ray ray = PixelRay(camera_, cam_from_world_, (col + 0.5) * sx, (row + 0.5) * sy);
      for (int a = 0; a < 3; ++a) {
        origins_[3 * k + a] = ray.origin[a];
        directions_[3 * k + a] = ray.direction[a];
      }
    }
    model::RenderRays(snapshot_->view, origins_.data(), directions_.data(), m, DropoutMode::Off(),
                      &result, nullptr, m);
    const double chunk_ms = std::chrono::duration<double, std::milli>(Clock::now() - c0).count();
    // Up at once, down slowly: a chunk is sized by the costly rays seen lately.
    const double per_ray = chunk_ms / m;
    ms_per_ray_ = per_ray > ms_per_ray_ ? per_ray : 0.8 * ms_per_ray_ + 0.2 * per_ray;
    last_chunk_ = m;
    std::copy(result.rgb.begin(), result.rgb.end(), level_rgb_.begin() + 3 * next_pixel_);
    next_pixel_ += m;
    last_rays_ += m;
    if (next_pixel_ >= total) {
      // Level done: show it.
      image_.width = level_w_;
      image_.height = level_h_;
      image_.rgb.resize(level_rgb_.size());
      for (size_t i = 0; i < level_rgb_.size(); ++i) {
        const float v = std::clamp(level_rgb_[i], 0.0f, 1.0f);
        image_.rgb[i] = static_cast<uint8_t>(std::lround(255.0f * v));
      }
      shown_level_ = level_;
      image_step_ = snapshot_->step;
      changed = true;
      if (level_ + 1 < options.levels) {
        StartLevel(level_ + 1, options);
      } else {
        complete_ = true;
      }
    }
    if (std::chrono::duration<double>(Clock::now() - t0).count() >= budget_s) break;
  }
  last_ms_ = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  return changed;
}

}  // namespace plantnerf::ui
