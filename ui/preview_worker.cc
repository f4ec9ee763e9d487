#include "ui/preview_worker.h"

#include <utility>

#include "core/util/threads.h"

namespace plantnerf::ui {

PreviewWorker::PreviewWorker() : thread_([this] { Loop(); }) {}

PreviewWorker::~PreviewWorker() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void PreviewWorker::Request(const Camera& camera_intrinsics, const Rigid3& cam_from_world,
                            std::shared_ptr<const ModelSnapshot> snapshot,
                            const PreviewOptions& options) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    job_.camera = camera_intrinsics;
    job_.cam_from_world = cam_from_world;
    job_.snapshot = std::move(snapshot);
    job_.options = options;
    granted_ = true;
  }
  wake_.notify_one();
}

bool PreviewWorker::Take(Rgb8Image* image, PreviewStatus* status) {
  std::lock_guard<std::mutex> lock(mutex_);
  *status = status_;
  if (published_version_ == taken_version_) return false;
  taken_version_ = published_version_;
  *image = published_;
  return true;
}

void PreviewWorker::WaitIdle() {
  std::unique_lock<std::mutex> lock(mutex_);
  idle_.wait(lock, [&] { return !busy_ && !granted_; });
}

void PreviewWorker::Loop() {
  NiceThisThread(kPreviewNice);
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    wake_.wait(lock, [&] { return stop_ || granted_; });
    if (stop_) break;
    granted_ = false;
    busy_ = true;
    const Job job = job_;
    lock.unlock();
    const bool changed = preview_.Step(job.camera, job.cam_from_world, job.snapshot, job.options);
    lock.lock();
    if (changed) {
      published_ = preview_.image();
      ++published_version_;
    }
    status_.shown_level = preview_.shown_level();
    status_.complete = preview_.complete();
    status_.image_step = preview_.image_step();
    status_.last_ms = preview_.last_ms();
    status_.last_rays = preview_.last_rays();
    ++status_.steps;
    busy_ = false;
    idle_.notify_all();
  }
  busy_ = false;
  idle_.notify_all();
}

}  // namespace plantnerf::ui
