// In-process training for the viewer: a train::Trainer runs on a worker thread (the UI never
// blocks on it), its iteration callback records the curves and, between steps, copies the field
// into a parameter snapshot that the preview renders from. The snapshot is never written while
// anyone reads it: the callback fills a free snapshot (one nobody holds) and publishes it; the
// UI takes a shared_ptr to the published one. Pause / Resume / Stop go to the trainer's own
// thread-safe controls.
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "core/field/field.h"
#include "core/field/occupancy_grid.h"
#include "core/model/ray_renderer.h"
#include "core/train/train_options.h"
#include "core/model/training_data.h"
#include "core/util/json.h"

namespace plantnerf::train {
class Trainer;
}  // namespace plantnerf::train

namespace plantnerf::ui {

class LogBuffer;

// Options of an in-process run.
// Start() trains the project the way it was trained before (RecordedTrainStageOptions in
// ui/project_training.h: background, data options, the user's overrides); the fields below that
// say so override that record.
struct LiveTrainingOptions {
  std::string preset;            // preset name or .json path ("": the project's, else fast)
  int64_t iterations = 0;        // 0: the preset's
  double time_budget_s = 0.0;    // wall-clock budget (0: none)
  int threads = 0;               // trainer threads (0: DefaultThreadCount())
  int nice = 5;                  // niceness added to the training threads (0–19), so the UI
                                 // thread wins the CPU when it needs it
  int log_interval = 10;         // steps between callbacks (curve points and snapshots)
  int downscale = 0;             // image downscale of the training data (0: the project's)
  int holdout_every = -1;        // held-out split (0: none; -1: the project's)
  std::vector<double> background;  // r, g, b in [0, 1] (empty: the project's, else the preset's)
  bool final_image_eval = true;  // render every held-out view in full at the end (the trainer's
                                 // heldout_image_eval; slow on a loaded machine)
  bool resume = false;           // continue from the project's model/checkpoint.bin when present
  bool write_outputs = true;     // write model/checkpoint.bin, config.json, train_log.csv and
                                 // train_summary.json of the project at the end (as the CLI does)

  // True when every field is in range; otherwise writes why to `error`.
  bool IsValid(std::string* error) const;
};

// A copy of the model between two steps, for rendering on another thread.
struct ModelSnapshot {
  std::unique_ptr<Field> field;         // fine field (no thread pool: Forward is re-entrant)
  std::unique_ptr<Field> coarse_field;  // hierarchical presets
  std::unique_ptr<OccupancyGrid> grid;  // march presets
  model::ModelView view;                // points at the members above
  int64_t step = 0;                     // steps trained when copied
  int64_t version = 0;                  // increases with every published snapshot
};

// The trained model of a checkpoint (model/checkpoint.bin) as a snapshot, for previewing a
// project that is not training. Throws UserError naming the file when it cannot be read.
std::shared_ptr<const ModelSnapshot> LoadModelSnapshot(const std::filesystem::path& checkpoint);

// What the UI shows about the run.
struct LiveTrainingStats {
  bool running = false;                // the worker is alive (loading or training)
  bool loading = false;                // reading the dataset / building the trainer
  bool paused = false;                 // paused by the user
  bool finished = false;               // Run() returned (or failed)
  int64_t step = 0;                    // steps done
  int64_t total_steps = 0;             // iterations of the run
  double elapsed_s = 0.0;              // active training time
  double iterations_per_second = 0.0;  // over the last callback window
  double loss = 0.0;                   // last window's mean loss
  double train_psnr = 0.0;             // dB
  double heldout_psnr = 0.0;           // dB (NaN: none yet)
  std::vector<float> curve_step, curve_loss, curve_psnr;  // one point per callback
  double run_iterations_per_second = 0.0;                 // whole run (set when Run() returned)
  train::TrainSummary summary;   // of the finished run (set when Run() returned)
  std::string message;           // what happened at the end ("" while running)
  int64_t snapshot_version = 0;  // version of the published snapshot (0: none)
};

// One run at a time.
class LiveTraining {
 public:
  // Log lines of the run go through the core log sink as usual; `log` is unused but kept for
  // symmetry with StageRunner (may be null).
  explicit LiveTraining(LogBuffer* log = nullptr) : log_(log) {}
  // Stops a running training and joins the worker.
  ~LiveTraining();
  LiveTraining(const LiveTraining&) = delete;
  LiveTraining& operator=(const LiveTraining&) = delete;

  // Starts training the project (its poses/transforms.json, as `plantnerf train P`) on a worker
  // thread; loading happens there too. Returns false (and says why in *error) when a run is
  // still going or the options are invalid; later failures go to the stats' message.
  bool Start(const std::filesystem::path& project, const LiveTrainingOptions& options,
             std::string* error = nullptr);
  // Starts training `data` with a resolved `config` (ResolveRunConfig output): tests and
  // in-memory scenes. Nothing is written.
  bool StartWithData(std::shared_ptr<const model::TrainingData> data, const Json& config,
                     const LiveTrainingOptions& options, std::string* error = nullptr);
  // Pause / resume / stop the run (no-ops when none). Thread-safe.
  void Pause();
  void Resume();
  void Stop();
  // Blocks until the worker has ended (tests, shutdown).
  void Wait();
  // True while the worker runs.
  bool running() const { return running_.load(); }
  // A copy of the stats. Thread-safe.
  LiveTrainingStats Stats() const;
  // The latest published snapshot (null before the first callback). Thread-safe.
  std::shared_ptr<const ModelSnapshot> Snapshot() const;

 private:
  // The worker's body around a trainer: callbacks, snapshots, outputs, stats.
  void RunTrainer(train::Trainer* trainer, const LiveTrainingOptions& options,
                  const std::filesystem::path& project);
  // Copies the trainer's model into a free snapshot and publishes it (training thread).
  void PublishSnapshot(train::Trainer* trainer);
  bool Launch(std::function<void()> body, std::string* error);

  LogBuffer* log_;
  std::thread thread_;
  std::atomic<bool> running_{false};
  mutable std::mutex mutex_;  // guards stats_, snapshots_, published_, trainer_, stop_requested_
  LiveTrainingStats stats_;
  std::vector<std::shared_ptr<ModelSnapshot>> snapshots_;  // recycled copies (at most 3)
  std::shared_ptr<ModelSnapshot> published_;
  int64_t next_version_ = 1;
  train::Trainer* trainer_ = nullptr;  // while it exists
  bool stop_requested_ = false;
  bool pause_requested_ = false;
};

}  // namespace plantnerf::ui
