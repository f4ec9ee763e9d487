// The progressive preview of the field being trained, from the viewer's current camera: a pass
// renders the view at 1/8 of its final size, then 1/4, 1/2 and 1/1 (the final size is the view
// size capped at PreviewOptions::max_width), each level shown as soon as it is complete. A
// camera move restarts at the coarsest level (so dragging stays fluid); when the camera rests
// the pass refines. A new parameter snapshot is taken when the pass is complete, and the next
// pass starts at 1/4 (no flash back to the coarsest picture). Work per call is bounded by a time
// budget: the rays are rendered in small chunks with RenderRays on the snapshot (never on
// parameters being updated). The viewer runs it on a thread of its own (ui/preview_worker.h).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"
#include "core/io/heatmap.h"
#include "ui/live_training.h"

namespace plantnerf::ui {

// Options of the preview.
struct PreviewOptions {
  double budget_ms = 8.0;  // rendering time per Step() call (> 0): per UI frame, on the preview
                           // thread (PreviewWorker), so it sets the preview's CPU share, not
                           // the frame time
  int max_width = 480;     // final width cap, pixels (≥ 16)
  int chunk_rays = 128;    // most rays per RenderRays call (≥ 1); fewer when the measured cost
                           // per ray says more would overrun the budget
  int levels = 4;          // 1/2^(levels−1) … 1/1 (1–6)

  // True when every field is in range; otherwise writes why to `error`.
  bool IsValid(std::string* error) const;
};

// One preview: Step() once per UI frame.
class ProgressivePreview {
 public:
  // Continues (or restarts) the pass for a view of `width` × `height` pixels seen by
  // `camera_intrinsics` (for that size) at `cam_from_world`, rendering with `snapshot` for at most
  // options.budget_ms. Returns true when image() changed. A null snapshot renders nothing.
  bool Step(const Camera& camera_intrinsics, const Rigid3& cam_from_world,
            std::shared_ptr<const ModelSnapshot> snapshot, const PreviewOptions& options);
  // The latest complete level (empty before the first).
  const Rgb8Image& image() const { return image_; }
  // Level of image() (0 = coarsest; -1: none) and whether the pass reached the final level.
  int shown_level() const { return shown_level_; }
  bool complete() const { return complete_; }
  // Step of the snapshot image() was rendered with.
  int64_t image_step() const { return image_step_; }
  // Rays rendered in the last Step() and its duration.
  int64_t last_rays() const { return last_rays_; }
  double last_ms() const { return last_ms_; }
  // Forgets the pass (next Step() starts at the coarsest level).
  void Reset();

 private:
  void StartLevel(int level, const PreviewOptions& options);

  std::string pose_key_;
  std::shared_ptr<const ModelSnapshot> snapshot_;
  int64_t snapshot_version_ = 0;
  Camera camera_;  // full-size intrinsics of the pass
  Rigid3 cam_from_world_;
  int level_ = 0;  // level being rendered
  int level_w_ = 0, level_h_ = 0;
  int64_t next_pixel_ = 0;
  std::vector<float> level_rgb_;
  std::vector<float> origins_, directions_;
  Rgb8Image image_;
  int shown_level_ = -1;
  bool complete_ = false;
  int64_t image_step_ = 0;
  int64_t last_rays_ = 0;
  double last_ms_ = 0.0;
  double ms_per_ray_ = 0.0;  // measured cost of a ray (up at once, down slowly; 0: unknown)
  int64_t last_chunk_ = 4;   // rays in the last chunk (the next grows at most 2×)
};

}  // namespace plantnerf::ui
