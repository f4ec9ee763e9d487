// Trainer::Run: the training loop (see trainer.h).
#include <chrono>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "core/train/train_step.h"
#include "core/train/trainer.h"
#include "core/util/check.h"
#include "core/util/logging.h"

namespace plantnerf::train {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using Clock = std::chrono::steady_clock;

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

// Running means between two reports.
struct Window {
  double loss = 0, mse = 0;
  int64_t steps = 0, samples = 0;
  double start_s = 0;
};

}  // namespace

TrainSummary Trainer::Run() {
  stop_requested_ = false;
  TrainSummary summary;
  summary.start_iteration = step_;
  summary.best_heldout_psnr = best_heldout_psnr_;
  std::vector<std::string> notes = data_->notes();
  const bool has_heldout = !data_->heldout_views().empty();
  if (!has_heldout && options_.early_stop) notes.push_back("no held-out views: early stop is off");

  const Clock::time_point start = Clock::now();
  Clock::time_point last_checkpoint = start;
  Clock::duration paused{0};
  auto active_s = [&] { return Seconds(Clock::now() - start - paused); };
  int64_t total_samples = 0;
  Window window;
  model::RayBatch batch;
  TakeSnapshot();
  Termination termination = Termination::kIterations;

  // Rolls back after a non-finite step; returns false when the run has diverged.
  auto roll_back = [&](const char* what) {
    field_->ZeroGrad();
    if (coarse_field_) coarse_field_->ZeroGrad();
    const int64_t bad_step = step_;
    ++rollbacks_;
    RestoreSnapshot();
    if (rollbacks_ > options_.max_rollbacks) {
      const std::string note = fmt::format(
          "training diverged: {} at step {} ({} rollbacks, more than max_rollbacks = {}); the "
          "model is the last good state (step {}). Lower the learning rate (--lr, now {:.3g}).",
          what, bad_step, rollbacks_, options_.max_rollbacks, step_,
          options_.learning_rate * lr_scale_);
      LogError("{}", note);
      notes.push_back(note);
      return false;
    }
    lr_scale_ *= 0.5;
    const std::string note = fmt::format(
        "{} at step {}: rolled back to step {} and halved the learning rate (scale {:.3g})", what,
        bad_step, step_, lr_scale_);
    LogWarning("{}", note);
    notes.push_back(note);
    return true;
  };

  while (step_ < options_.iterations) {
    if (stop_requested_) {
      termination = Termination::kUserStop;
      break;
    }
    if (IsPaused()) {
      const Clock::time_point p0 = Clock::now();
      WaitWhilePaused();
      paused += Clock::now() - p0;
      continue;
    }
    if (options_.time_budget_s > 0 && active_s() >= options_.time_budget_s) {
      termination = Termination::kTimeBudget;
      break;
    }
    const float progress = static_cast<float>(AnnealingProgressAt(step_));
    field_->SetFrequencyAnnealing(progress);
    if (coarse_field_) coarse_field_->SetFrequencyAnnealing(progress);

    // While the occupancy grid is in its warm-up nothing is pruned: optionally a coarser march.
    const bool grid_warmup =
        !sampling_.Hierarchical() && grid_->NumUpdates() <= grid_->options().warmup_updates;
    if (options_.warmup_march_step_factor > 1.0 && !sampling_.Hierarchical()) {
      step_runner_->SetMarchStepScale(
          grid_warmup ? static_cast<float>(options_.warmup_march_step_factor) : 1.0f);
    }
    data_->SampleTrainBatch(options_.batch_rays, &rng_, &batch, options_.plant_ray_fraction);
    StepLoss loss;
    loss.photometric = options_.loss;
    if (step_ < options_.mse_warmup_steps) loss.photometric.kind = LossKind::kMse;
    loss.lambda_distortion = options_.DistortionWeightAt(step_);
    loss.coarse_weight = options_.coarse_loss_weight;
    const StepResult result =
        step_runner_->Run(batch.origins.data(), batch.directions.data(), batch.rgb.data(),
                          batch.size(), loss, DeriveSeed(options_.seed, static_cast<uint64_t>(step_)),
                          pool_.get(), batch.background.empty() ? nullptr : batch.background.data());
    if (!result.finite) {
      if (!roll_back("non-finite loss or gradient")) {
        termination = Termination::kDiverged;
        break;
      }
      continue;
    }
    const double lr = LearningRateAt(step_) * lr_scale_;
    adam_->Step(MakeParamViews(AllBlocks()), lr, pool_.get());
    field_->ZeroGrad();
    if (coarse_field_) coarse_field_->ZeroGrad();
    ++step_;
    total_samples += result.num_samples;
    window.loss += result.loss;
    window.mse += result.mse;
    window.samples += result.num_samples;
    ++window.steps;

    const int update_interval = grid_warmup && options_.occupancy_warmup_interval > 0
                                    ? options_.occupancy_warmup_interval
                                    : options_.occupancy_update_interval;
    if (!sampling_.Hierarchical() && step_ % update_interval == 0) {
      grid_->Update(*field_, DeriveSeed(options_.seed ^ 0x0CCULL, static_cast<uint64_t>(step_)),
                    pool_.get());
    }
    const bool checkpoint_by_step = !checkpoint_path_.empty() && options_.checkpoint_interval > 0 &&
                                    step_ % options_.checkpoint_interval == 0;
    // A checkpoint due by time takes no snapshot (the rollback state stays a function of the
    // steps) and is skipped while the parameters are not finite.
    const bool checkpoint_now =
        checkpoint_by_step ||
        (!checkpoint_path_.empty() && checkpoint_seconds_ > 0 &&
         Seconds(Clock::now() - last_checkpoint) >= checkpoint_seconds_ && ParametersFinite());
    if (step_ % options_.snapshot_interval == 0 || checkpoint_by_step) {
      if (!ParametersFinite()) {
        if (!roll_back("non-finite parameters")) {
          termination = Termination::kDiverged;
          break;
        }
        continue;
      }
      TakeSnapshot();
    }
    bool evaluated = false;
    if (has_heldout && options_.eval_interval > 0 && step_ % options_.eval_interval == 0) {
      last_heldout_psnr_ = EvaluatePsnr(true, options_.eval_rays);
      evaluated = true;
      if (!std::isfinite(best_heldout_psnr_) ||
          last_heldout_psnr_ > best_heldout_psnr_ + options_.early_stop_min_delta_db) {
        best_heldout_psnr_ = last_heldout_psnr_;
        evals_since_best_ = 0;
      } else {
        ++evals_since_best_;
      }
    }
    if (step_ % options_.log_interval == 0 || evaluated || step_ == options_.iterations) {
      const double now_s = active_s();
      IterationInfo info;
      info.step = step_;
      info.total_steps = options_.iterations;
      info.elapsed_s = now_s;
      info.loss = window.steps > 0 ? window.loss / window.steps : 0.0;
      info.train_psnr = model::PsnrFromMse(window.steps > 0 ? window.mse / window.steps : kNaN);
      info.heldout_psnr = last_heldout_psnr_;
      info.learning_rate = lr;
      const double dt = std::max(1e-9, now_s - window.start_s);
      info.iterations_per_second = window.steps / dt;
      info.samples_per_second = window.samples / dt;
      info.samples_per_ray = step_runner_->SamplesPerRay();
      info.occupied_fraction = sampling_.Hierarchical() ? 1.0 : grid_->OccupiedFraction();
      log_rows_.push_back(fmt::format("{},{:.3f},{:.6g},{:.4f},{:.4f},{:.6g},{:.2f},{:.6g},{:.4f}",
                                      info.step, info.elapsed_s, info.loss, info.train_psnr,
                                      info.heldout_psnr, info.learning_rate, info.samples_per_ray,
                                      info.samples_per_second, info.occupied_fraction));
      if (iteration_callback_) iteration_callback_(info);
      window = Window();
      window.start_s = now_s;
    }
    if (checkpoint_now) {
      last_checkpoint = Clock::now();
      SaveCheckpoint(checkpoint_path_);
      WriteLog();
      if (checkpoint_callback_) checkpoint_callback_({step_, checkpoint_path_});
    }
    if (evaluated && options_.early_stop && evals_since_best_ >= options_.early_stop_patience) {
      termination = Termination::kConverged;
      notes.push_back(fmt::format(
          "held-out PSNR has not improved by {} dB for {} evaluations (best {:.2f} dB): stopped",
          options_.early_stop_min_delta_db, evals_since_best_, best_heldout_psnr_));
      break;
    }
  }

  summary.termination = termination;
  summary.iterations = step_;
  summary.seconds = active_s();
  summary.iterations_per_second =
      summary.seconds > 0 ? (step_ - summary.start_iteration) / summary.seconds : 0.0;
  summary.samples_per_second = summary.seconds > 0 ? total_samples / summary.seconds : 0.0;
  summary.final_train_psnr = EvaluatePsnr(false, options_.eval_rays);
  summary.heldout_psnr = has_heldout ? EvaluatePsnr(true, options_.eval_rays) : kNaN;
  if (std::isfinite(summary.heldout_psnr) &&
      (!std::isfinite(best_heldout_psnr_) || summary.heldout_psnr > best_heldout_psnr_)) {
    best_heldout_psnr_ = summary.heldout_psnr;
  }
  summary.best_heldout_psnr = best_heldout_psnr_;
  summary.rollbacks = rollbacks_;
  summary.occupied_fraction = sampling_.Hierarchical() ? 1.0 : grid_->OccupiedFraction();
  double heldout_pixels = 0;
  for (int v : data_->heldout_views()) {
    heldout_pixels += double(data_->views()[v].camera.width) * data_->views()[v].camera.height;
  }
  const double per_ray = sampling_.Hierarchical()
                             ? sampling_.coarse_samples + sampling_.fine_samples
                             : std::max(1.0, step_runner_->SamplesPerRay());
  const bool image_eval_affordable =
      heldout_pixels * per_ray <= options_.heldout_image_eval_max_samples;
  if (has_heldout && options_.heldout_image_eval && !image_eval_affordable) {
    notes.push_back(fmt::format(
        "held-out views not rendered in full for SSIM: ~{:.3g} field samples ({:.0f} samples/ray) "
        "is more than heldout_image_eval_max_samples = {:.3g}; use plantnerf render --all-test",
        heldout_pixels * per_ray, per_ray, options_.heldout_image_eval_max_samples));
  }
  if (has_heldout && options_.heldout_image_eval && image_eval_affordable &&
      termination != Termination::kDiverged) {
    const Clock::time_point e0 = Clock::now();
    summary.heldout_views = EvaluateViews(View(), *data_, data_->heldout_views(), ssim_, pool_.get());
    summary.heldout_image_psnr = MeanPsnr(summary.heldout_views);
    summary.heldout_ssim = MeanSsim(summary.heldout_views);
    summary.heldout_psnr_plant = PooledPlantPsnr(summary.heldout_views);
    LogInfo("held-out views in full ({}): PSNR {:.2f} dB, SSIM {:.4f}{} ({:.1f} s to render)",
            summary.heldout_views.size(), summary.heldout_image_psnr, summary.heldout_ssim,
            std::isfinite(summary.heldout_psnr_plant)
                ? fmt::format(", plant pixels {:.2f} dB", summary.heldout_psnr_plant)
                : std::string(),
            Seconds(Clock::now() - e0));
  }
  for (const auto& note : notes) {
    summary.message += (summary.message.empty() ? "" : " ") + note + (note.back() == '.' ? "" : ".");
  }
  if (!checkpoint_path_.empty()) {
    SaveCheckpoint(checkpoint_path_);
    if (checkpoint_callback_) checkpoint_callback_({step_, checkpoint_path_});
  }
  WriteLog();
  return summary;
}

}  // namespace plantnerf::train
