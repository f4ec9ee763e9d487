// The training controller (after COLMAP's controllers and Ceres' IterationCallback): Run() does
// the work on the calling thread; Pause(), Resume() and RequestStop() may be called from any
// other thread; callbacks report iterations and checkpoints and never call back into the core.
//
// One step: draw a ray batch → sample (march or hierarchical) → field forward → composite →
// loss (MSE warm-up, then NLL / β-NLL) + λ·distortion → backward → lazy Adam → zero grads;
// every `occupancy_update_interval` steps the occupancy grid is updated, every `eval_interval`
// steps held-out PSNR is measured (early stop on a plateau), every `snapshot_interval` steps the
// state is kept in memory, and a non-finite loss or gradient rolls back to that state with the
// learning rate halved (logged and reported in the summary).
//
// Determinism: for a fixed seed and thread count, the run is a pure function of the step; a run
// resumed from a checkpoint at step k continues bit for bit like the uninterrupted run.
//
// Changing the total (a resume with another `iterations`, or SetIterations) at step k: from k on
// the run follows the schedules of a run planned for the new total (learning rate, annealing),
// with one exception: the frequency annealing never goes back (levels that were on at k stay
// on; `annealing_floor` in the config records it). A total below k is refused (UserError).
#pragma once

#include <atomic>
#include <condition_variable>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "core/field/field.h"
#include "core/field/occupancy_grid.h"
#include "core/train/adam.h"
#include "core/model/checkpoint.h"
#include "core/model/ray_renderer.h"
#include "core/train/train_options.h"
#include "core/model/training_data.h"
#include "core/train/train_step.h"
#include "core/train/view_metrics.h"
#include "core/util/json.h"
#include "core/util/rng.h"
#include "core/util/threads.h"

namespace plantnerf::train {

// Reported to the iteration callback every `log_interval` steps (and at evaluations).
struct IterationInfo {
  int64_t step = 0;              // steps completed
  int64_t total_steps = 0;       // TrainOptions::iterations
  double elapsed_s = 0;          // active time of this Run() (pauses excluded)
  double loss = 0;               // mean batch loss since the last report
  double train_psnr = 0;         // PSNR of the mean batch MSE since the last report
  double heldout_psnr = 0;       // latest held-out PSNR (NaN: none yet / no held-out views)
  double learning_rate = 0;      // current learning rate
  double iterations_per_second = 0;  // since the last report
  double samples_per_second = 0;     // field samples per second since the last report
  double samples_per_ray = 0;        // mean over the last step
  double occupied_fraction = 1;      // occupancy grid fill
};

// Reported after each checkpoint is written.
struct CheckpointInfo {
  int64_t step = 0;                // steps in the checkpoint
  std::filesystem::path path;      // where it was written
};

// The capacity rule (auto_capacity): finest hash-grid resolution N_max = clamp(1/footprint, 64,
// 4096), where footprint is the median pixel footprint at the scene centre in unit-box units
// (one grid cell per pixel), and table size T = 2^clamp(ceil(log2(2·N_max²)), 15, 20) (a
// surface-sized table at the finest level: about 2 N² entries). Returns the field config with
// encoding.max_resolution and encoding.log2_hashmap_size set; other otypes are unchanged.
Json ApplyCapacityRule(const Json& field_config, const model::TrainingData& data);

// Resolves the full config of a run: the preset (LoadPreset output) with training options from
// its "training" section overridden by `overrides` (the CLI's), the capacity rule applied and the
// scene box recorded. Throws UserError for invalid options.
Json ResolveRunConfig(const Json& preset, const Json& overrides, const model::TrainingData& data);

// The controller.
class Trainer {
 public:
  // `config` is ResolveRunConfig's output; `data` must outlive the trainer. Builds the field(s)
  // from the config (parameters initialised from the seed), the occupancy grid and the optimiser.
  // Throws UserError for invalid options.
  Trainer(const Json& config, const model::TrainingData* data);
  ~Trainer();
  Trainer(const Trainer&) = delete;
  Trainer& operator=(const Trainer&) = delete;

  // Where to write checkpoints (every checkpoint_interval steps and at the end); empty: none.
  void SetCheckpointPath(std::filesystem::path path) { checkpoint_path_ = std::move(path); }
  // Also writes a checkpoint when this many wall-clock seconds have passed since the last one (or
  // the start of Run()), whatever the step; 0 (default): by steps only. A run on a cluster sets it
  // so that a SIGKILL loses at most that much work. Checkpoints do not change the result.
  void SetCheckpointSeconds(double seconds) { checkpoint_seconds_ = seconds; }
  // Where to write the training log CSV (rewritten atomically at each checkpoint and at the end).
  void SetLogPath(std::filesystem::path path) { log_path_ = std::move(path); }
  // Called on the training thread every log_interval steps.
  void SetIterationCallback(std::function<void(const IterationInfo&)> callback) {
    iteration_callback_ = std::move(callback);
  }
  // Called on the training thread after each checkpoint.
  void SetCheckpointCallback(std::function<void(const CheckpointInfo&)> callback) {
    checkpoint_callback_ = std::move(callback);
  }

  // The SSIM used for the held-out views at the end of Run() (core/eval's Ssim; the CLI sets it).
  // Without one the summary's SSIM is NaN (PSNR of the full views is still computed).
  void SetSsimFunction(SsimFunction ssim) { ssim_ = std::move(ssim); }

  // Trains until `iterations`, the time budget, a plateau, divergence or RequestStop(). May be
  // called again after it returned (e.g. with more iterations after SetIterations()).
  TrainSummary Run();
  // Blocks the training loop before its next step until Resume(). Thread-safe.
  void Pause();
  // Lets a paused loop continue. Thread-safe.
  void Resume();
  // Ends Run() after the current step (with a final checkpoint). Thread-safe.
  void RequestStop();
  // True while paused.
  bool IsPaused() const;

  // Restores a checkpoint written by a trainer with the same config (parameters, Adam, step,
  // RNG, grid, controller state). Throws UserError when it does not match. When this trainer's
  // `iterations` differs from the checkpoint's, the run goes on as SetIterations() says; a total
  // smaller than the checkpoint's step is a UserError naming the file, the step and both totals.
  void LoadCheckpoint(const std::filesystem::path& path);
  // Writes the current state (WriteCheckpoint) to `path`.
  void SaveCheckpoint(const std::filesystem::path& path) const;
  // The current state as a Checkpoint.
  model::Checkpoint MakeCheckpoint() const;

  // Changes the total number of iterations (≥ step(), > 0): from the current step on, the
  // learning rate and the annealing are those of a run planned for `iterations`, except that
  // the annealing progress never falls below its value at the current step.
  void SetIterations(int64_t iterations);

  // Steps completed.
  int64_t step() const { return step_; }
  // The resolved config (as saved in checkpoints and model/config.json).
  const Json& config() const { return config_; }
  // The options in use.
  const TrainOptions& options() const { return options_; }
  // The learning rate of step `step` (before rollback halvings) and its frequency-annealing
  // progress in [0, 1] (1: every level on), for the current total.
  double LearningRateAt(int64_t step) const;
  double AnnealingProgressAt(int64_t step) const;
  // The field, the coarse field (hierarchical presets; else null), the grid.
  Field& field() { return *field_; }
  Field* coarse_field() { return coarse_field_.get(); }
  const OccupancyGrid& occupancy_grid() const { return *grid_; }
  // What RenderRays needs.
  model::ModelView View() const;
  // PSNR of a deterministic render (no dropout) of a fixed subset of n rays of the training or
  // held-out views; NaN when there are none.
  double EvaluatePsnr(bool heldout, int64_t n);

 private:
  struct Snapshot;
  void TakeSnapshot();
  void RestoreSnapshot();
  void ApplyCheckpoint(const model::Checkpoint& checkpoint, const std::string& where);
  void SetAnnealingFloor(double floor);
  std::vector<ParameterBlock*> AllBlocks();
  bool ParametersFinite();
  void WriteLog() const;
  void WaitWhilePaused();

  Json config_;
  TrainOptions options_;
  double annealing_floor_ = 0.0;  // the annealing progress never falls below this
  const model::TrainingData* data_;
  std::unique_ptr<ThreadPool> pool_;
  std::unique_ptr<Field> field_;
  std::unique_ptr<Field> coarse_field_;
  std::unique_ptr<OccupancyGrid> grid_;
  std::unique_ptr<Adam> adam_;
  std::unique_ptr<TrainStep> step_runner_;
  model::SamplingOptions sampling_;
  SceneBox box_;
  float beta_min_ = 1e-3f;
  Rng rng_;
  int64_t step_ = 0;
  double lr_scale_ = 1.0;
  int rollbacks_ = 0;
  double best_heldout_psnr_;
  int evals_since_best_ = 0;
  double last_heldout_psnr_;
  std::unique_ptr<Snapshot> snapshot_;
  std::vector<std::string> log_rows_;
  std::filesystem::path checkpoint_path_;
  double checkpoint_seconds_ = 0.0;
  std::filesystem::path log_path_;
  std::function<void(const IterationInfo&)> iteration_callback_;
  std::function<void(const CheckpointInfo&)> checkpoint_callback_;
  SsimFunction ssim_;
  std::atomic<bool> stop_requested_{false};
  mutable std::mutex pause_mutex_;
  std::condition_variable pause_cv_;
  bool paused_ = false;
};

}  // namespace plantnerf::train
