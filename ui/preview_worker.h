// The live preview on a thread of its own. The UI thread posts the camera and the newest snapshot
// once a frame (Request) and takes a level when one is finished (Take); the rays never run on the
// UI thread, so a frame costs the same with the preview on or off, and a slow chunk of rays (or a
// busy CPU) delays the preview, not the frame. Each Request grants the worker one budget of work
// (PreviewOptions::budget_ms; grants do not pile up while it is busy), so the preview's share of
// the CPU per UI frame is what the synchronous preview had. The thread runs a few nice levels
// below the UI thread and above the trainer (kPreviewNice).
#pragma once

#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <thread>

#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"
#include "core/io/heatmap.h"
#include "ui/live_training.h"
#include "ui/preview.h"

namespace plantnerf::ui {

// Nice levels the preview thread runs below the UI thread (the trainer's default is 5 below).
inline constexpr int kPreviewNice = 3;

// What the preview shows, as of the last finished Step on the worker.
struct PreviewStatus {
  int shown_level = -1;     // level of the taken image (0 = coarsest; -1: none)
  bool complete = false;    // the pass reached the final level
  int64_t image_step = 0;   // training step of the snapshot the image was rendered with
  double last_ms = 0.0;     // duration of the worker's last Step, ms
  int64_t last_rays = 0;    // rays it rendered
  int64_t steps = 0;        // Steps run since the worker started (one per grant at most)
};

// A ProgressivePreview driven from another thread. Not copyable; one per UiRenderer.
class PreviewWorker {
 public:
  // Starts the worker thread (it waits for a Request).
  PreviewWorker();
  // Stops the thread after its current step.
  ~PreviewWorker();
  PreviewWorker(const PreviewWorker&) = delete;
  PreviewWorker& operator=(const PreviewWorker&) = delete;

  // The view to render (as ProgressivePreview::Step takes it) and one budget of work for it.
  // Returns at once. A null snapshot renders nothing.
  void Request(const Camera& camera_intrinsics, const Rigid3& cam_from_world,
               std::shared_ptr<const ModelSnapshot> snapshot, const PreviewOptions& options);
  // Copies the status into `status` and, when a level newer than the last one taken is finished,
  // the picture into `image`; returns true then (both read under one lock, so they agree).
  bool Take(Rgb8Image* image, PreviewStatus* status);
  // Blocks until the worker has spent its grant (tests and screenshots; a UI frame never waits).
  void WaitIdle();

 private:
  void Loop();

  struct Job {
    Camera camera;
    Rigid3 cam_from_world;
    std::shared_ptr<const ModelSnapshot> snapshot;
    PreviewOptions options;
  };

  std::mutex mutex_;
  std::condition_variable wake_;  // a grant or stop
  std::condition_variable idle_;  // a step ended
  Job job_;                       // the latest request
  bool granted_ = false;          // a budget of work is waiting
  bool busy_ = false;             // a step is running
  bool stop_ = false;
  Rgb8Image published_;           // the newest finished level
  int64_t published_version_ = 0, taken_version_ = 0;
  PreviewStatus status_;
  ProgressivePreview preview_;    // used by the worker thread only
  std::thread thread_;            // last: starts after the members above exist
};

}  // namespace plantnerf::ui
