// Options of a training run (the "training" section of a preset, overridable from the CLI) and
// the summary of a finished run.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "core/train/adam.h"
#include "core/train/losses.h"
#include "core/util/json.h"
#include "core/util/options.h"

namespace plantnerf::train {

// Everything that controls one training run. Defaults are the `fast` preset's; a preset's
// "training" section overrides them key by key (the JSON keys are the field names).
struct TrainOptions {
  std::string preset = "fast";     // preset name or path the run was configured from
  int64_t iterations = 3000;       // optimisation steps in all (> 0)
  double time_budget_s = 0.0;      // wall-clock limit in seconds; 0: none (stops early, cleanly)
  int batch_rays = 4096;           // rays per step (> 0)
  uint64_t seed = 0x5eedULL;       // seeds parameters, batches, dropout masks, jitter
  int threads = 0;                 // worker threads; 0: DefaultThreadCount()

  // Learning rate and its schedule (LrSchedule semantics; the decay ends at `iterations`).
  double learning_rate = 1e-2;     // peak learning rate (> 0)
  int64_t lr_warmup_steps = 100;   // linear warm-up steps
  std::string lr_decay = "exponential";  // "constant" | "exponential" | "cosine"
  double lr_decay_start_fraction = 0.3;  // decay starts at this fraction of `iterations`
  double lr_final_factor = 0.1;    // the rate at the end as a fraction of the peak
  AdamOptions adam;                // β1, β2, ε, weight decay

  // Losses.
  LossOptions loss;                // photometric loss (nll | beta_nll | mse) and its options
  int64_t mse_warmup_steps = 200;  // plain MSE for the first steps (β gets no gradient); 0: none
  double lambda_distortion = 0.01; // weight of the mip-NeRF 360 distortion loss (≥ 0)
  int64_t distortion_delay_steps = 0;  // distortion weight 0 before this step (≥ 0): on a dark
                                   // background an early distortion term empties the field
                                   // before the plant has formed (docs/results.md, "Dark
                                   // backgrounds")
  int64_t distortion_ramp_steps = 0;   // then a linear ramp to lambda_distortion over this many
                                   // steps (≥ 0; 0: full weight at once)
  double coarse_loss_weight = 1.0; // hierarchical presets: weight of the coarse network's MSE

  // Sparse-view regulariser (FreeNeRF): frequencies / hash levels switched on gradually.
  bool frequency_annealing = true;         // on/off
  double annealing_fraction = 0.3;         // all frequencies on after this fraction of iterations

  // Occupancy grid.
  int occupancy_update_interval = 16;      // steps between grid updates (> 0)
  int occupancy_warmup_interval = 0;       // steps between grid updates while the grid is in its
                                           // warm-up (every cell occupied); 0: the same as
                                           // occupancy_update_interval. Shorter ends the
                                           // expensive all-cells phase in fewer steps.
  double warmup_march_step_factor = 1.0;   // march step × this while the grid is in its warm-up
                                           // (≥ 1; fewer samples per ray while nothing is pruned;
                                           // the coarse annealed levels train first anyway)

  // Scene and capacity.
  double bounds_margin = 0.1;              // the scene box is grown by this fraction of its size
  bool auto_capacity = true;               // choose hash-table size and finest grid resolution
                                           // from the scene extent and image resolution
  float background[3] = {0.0f, 0.0f, 0.0f};// colour behind the scene (rgb in [0,1])
  // Share of each batch drawn from the training views' plant pixels (their masks), the rest
  // uniformly over all pixels, so a plant covering a few % of the frame still gets trained
  // (thin stems); in [0, 1). Views without masks: uniform.
  double plant_ray_fraction = 0.25;

  // Evaluation and early stopping.
  int64_t eval_interval = 250;             // steps between held-out evaluations; 0: never
  int eval_rays = 4096;                    // held-out rays per evaluation (fixed subset)
  bool early_stop = true;                  // stop when held-out PSNR plateaus
  int early_stop_patience = 4;             // evaluations without improvement before stopping
  double early_stop_min_delta_db = 0.05;   // improvement smaller than this does not count
  bool heldout_image_eval = true;          // at the end of Run(), render every held-out view in
                                           // full for the summary's image PSNR and SSIM (SSIM
                                           // needs Trainer::SetSsimFunction)
  double heldout_image_eval_max_samples = 5e7;  // skip that render (with a note) when it would
                                           // take more field samples than this (estimated from
                                           // the last step's samples per ray: a grid still in
                                           // its warm-up samples every cell)

  // Robustness.
  int64_t snapshot_interval = 100;         // steps between in-memory good states (rollback)
  int max_rollbacks = 4;                   // NaN/Inf rollbacks before the run is declared diverged

  // Output.
  int64_t checkpoint_interval = 1000;      // steps between checkpoints when a path is set; 0: end only
  int64_t log_interval = 50;               // steps between training-log rows / iteration callbacks

  // The fields of these options: key, rule, help and CLI flag, declared once (core/util/options.h).
  // IsValid, ToJson and UpdateFromJson below are the table's.
  static const OptionTable<TrainOptions>& Table();
  // Checks every field; on failure writes "<field>: <why> (got <value>)" to *error.
  bool IsValid(std::string* error) const;

  // The options as JSON (every field; the keys are the field names).
  Json ToJson() const;
  // Overrides the fields present in `j` (a preset's "training" section). Throws UserError naming
  // `context` and the key for a value of the wrong type or an unknown key.
  void UpdateFromJson(const Json& j, const std::string& context);
  // The schedule these options describe.
  LrSchedule Schedule() const;
  // The distortion weight at `step`: lambda_distortion after the delay and the ramp.
  double DistortionWeightAt(int64_t step) const;
};

// Whole-image scores of one rendered view (core/train/view_metrics.h computes them).
struct ViewMetrics {
  int view = -1;           // index into TrainingData::views()
  std::string name;        // frame name
  bool heldout = false;    // a held-out view
  double psnr = 0.0;       // PSNR of the full render against the image (dB)
  double ssim = std::numeric_limits<double>::quiet_NaN();  // mean SSIM (NaN when no SSIM function was given or the view is tiny)
  // PSNR over the view's plant pixels (its mask); NaN when the view has no mask or no plant.
  double psnr_plant = std::numeric_limits<double>::quiet_NaN();
  int64_t plant_pixels = 0;  // plant pixels of the view's mask
};

// Why a run ended.
enum class Termination {
  kIterations,   // reached `iterations`
  kTimeBudget,   // the time budget ran out
  kConverged,    // held-out PSNR plateaued (early stop)
  kUserStop,     // RequestStop()
  kDiverged,     // non-finite loss or parameters more than max_rollbacks times
};

// "iterations", "time_budget", "converged", "user_stop", "diverged".
std::string TerminationName(Termination t);

// The summary of a run (after Ceres' Solver::Summary).
struct TrainSummary {
  Termination termination = Termination::kIterations;  // why it ended
  int64_t iterations = 0;          // steps done in all (including those before a resume)
  int64_t start_iteration = 0;     // step the run started from (> 0 after a resume)
  double seconds = 0.0;            // wall time of this Run()
  double final_train_psnr = 0.0;   // PSNR on a fixed subset of training rays (dB)
  double heldout_psnr = 0.0;       // PSNR on the held-out rays (dB); NaN without held-out views
  double best_heldout_psnr = 0.0;  // best held-out PSNR seen during the run (NaN: none)
  double samples_per_second = 0.0; // field samples (forward + backward) per second
  double iterations_per_second = 0.0;  // steps per second
  int rollbacks = 0;               // NaN/Inf rollbacks
  double occupied_fraction = 1.0;  // occupancy grid fill at the end
  // Mean PSNR and mean SSIM of the full renders of the held-out views at the end of the run
  // (TrainOptions::heldout_image_eval); NaN when not evaluated (SSIM: no SSIM function given).
  double heldout_image_psnr = std::numeric_limits<double>::quiet_NaN();
  double heldout_ssim = std::numeric_limits<double>::quiet_NaN();
  // PSNR over the plant pixels of the held-out views, all pooled (their masks); NaN: no masks.
  double heldout_psnr_plant = std::numeric_limits<double>::quiet_NaN();
  std::vector<ViewMetrics> heldout_views;  // per held-out view (empty: not evaluated)
  std::string message;             // human-readable notes: warnings, rollbacks, why it stopped

  // One paragraph for the CLI.
  std::string BriefReport() const;
  // As JSON (for --json and project.json).
  Json ToJson() const;
};

}  // namespace plantnerf::train
