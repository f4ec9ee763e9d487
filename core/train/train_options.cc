#include "core/train/train_options.h"

#include <cmath>
#include <algorithm>
#include <array>

#include <fmt/format.h>

#include "core/util/check.h"

namespace plantnerf::train {
namespace {

using T = TrainOptions;

// Counts are bounded so that a typo cannot ask for days of work or terabytes of memory.
constexpr int64_t kMaxSteps = 100'000'000;

OptionTable<TrainOptions> MakeTable() {
  namespace r = rules;
  return OptionTable<T>()
      .Add("preset", &T::preset, {[](const std::string& v) { return !v.empty(); }, "must name a preset"},
           "preset name or path the run was configured from")
      .Add("iterations", &T::iterations, r::Positive<int64_t>(kMaxSteps), "optimisation steps in all")
      .Add("time_budget_s", &T::time_budget_s, r::InRange(0.0, 1e7),
           "wall-clock limit in seconds; 0: none")
      .Add("batch_rays", &T::batch_rays, r::Positive(1 << 22), "rays per step")
      .Add("seed", &T::seed, r::Any<uint64_t>(),
           "seeds parameters, batches, dropout masks, jitter")
      .Add("threads", &T::threads, r::NonNegative(4096), "worker threads; 0: DefaultThreadCount()")
      .Add("learning_rate", &T::learning_rate,
           {[](double v) { return v > 0 && std::isfinite(v); }, "must be a finite number > 0"},
           "peak learning rate")
      .Add("lr_warmup_steps", &T::lr_warmup_steps, r::NonNegative<int64_t>(kMaxSteps),
           "linear warm-up steps")
      .Add("lr_decay", &T::lr_decay, r::OneOf({"constant", "exponential", "cosine"}),
           "learning-rate decay after the warm-up")
      .Add("lr_decay_start_fraction", &T::lr_decay_start_fraction, r::InRightOpenRange(0.0, 1.0),
           "the decay starts at this fraction of the iterations")
      .Add("lr_final_factor", &T::lr_final_factor, r::Any<double>(),
           "the rate at the end as a fraction of the peak")
      .AddWith<double>("adam_beta1", [](T& o) -> double& { return o.adam.beta1; }, r::Any<double>(),
                       "Adam's first-moment decay")
      .AddWith<double>("adam_beta2", [](T& o) -> double& { return o.adam.beta2; }, r::Any<double>(),
                       "Adam's second-moment decay")
      .AddWith<double>("adam_epsilon", [](T& o) -> double& { return o.adam.epsilon; },
                       r::Any<double>(), "added to sqrt(v̂)")
      .AddWith<double>("weight_decay", [](T& o) -> double& { return o.adam.weight_decay; },
                       r::Any<double>(), "weight decay λ for blocks that set none")
      .AddWith<bool>("decoupled_weight_decay",
                     [](T& o) -> bool& { return o.adam.decoupled_weight_decay; }, r::Any<bool>(),
                     "true: AdamW; false: L2 added to the gradient")
      .AddConverted<std::string>(
          "loss", [](const T& o) { return std::string(LossKindName(o.loss.kind)); },
          [](T* o, const std::string& name) {
            const auto kind = LossKindFromName(name);
            if (!kind) throw UserError("loss", "unknown loss", name, "nll, beta_nll or mse");
            o->loss.kind = *kind;
          },
          r::Any<std::string>(), "photometric loss: nll, beta_nll or mse")
      .AddWith<double>("beta_nll_exponent", [](T& o) -> double& { return o.loss.beta_nll_exponent; },
                       r::Any<double>(), "γ of β-NLL")
      .AddWith<double>("min_beta", [](T& o) -> double& { return o.loss.min_beta; }, r::Any<double>(),
                       "β_ray is clamped to at least this")
      .Add("mse_warmup_steps", &T::mse_warmup_steps, r::NonNegative<int64_t>(kMaxSteps),
           "plain MSE for the first steps (β gets no gradient)", "--mse-warmup-steps")
      .Add("lambda_distortion", &T::lambda_distortion, r::InRange(0.0, 1e6),
           "weight of the distortion loss", "--lambda-distortion")
      .Add("distortion_delay_steps", &T::distortion_delay_steps, r::NonNegative<int64_t>(kMaxSteps),
           "distortion weight 0 before this step")
      .Add("distortion_ramp_steps", &T::distortion_ramp_steps, r::NonNegative<int64_t>(kMaxSteps),
           "then a linear ramp to lambda_distortion over this many steps")
      .Add("coarse_loss_weight", &T::coarse_loss_weight, r::InRange(0.0, 1e6),
           "hierarchical presets: weight of the coarse network's MSE")
      .Add("frequency_annealing", &T::frequency_annealing, r::Any<bool>(),
           "FreeNeRF-style frequency annealing on/off")
      .Add("annealing_fraction", &T::annealing_fraction, r::InHalfOpenRange(0.0, 1.0),
           "all frequencies on after this fraction of the iterations", "--annealing-fraction")
      .Add("occupancy_update_interval", &T::occupancy_update_interval, r::Positive(1 << 30),
           "steps between occupancy-grid updates")
      .Add("occupancy_warmup_interval", &T::occupancy_warmup_interval,
           {[](int v) { return v >= 0 && v <= (1 << 30); },
            "must lie in [0, 1073741824] (0: occupancy_update_interval)"},
           "steps between grid updates during its warm-up; 0: occupancy_update_interval")
      .Add("warmup_march_step_factor", &T::warmup_march_step_factor, r::InRange(1.0, 64.0),
           "march step × this while the grid is in its warm-up")
      .Add("bounds_margin", &T::bounds_margin, r::InRange(0.0, 2.0),
           "the scene box is grown by this fraction of its size")
      .Add("auto_capacity", &T::auto_capacity, r::Any<bool>(),
           "choose hash-table size and finest resolution from the scene and images")
      .AddConverted<std::array<float, 3>>(
          "background",
          [](const T& o) { return std::array<float, 3>{o.background[0], o.background[1], o.background[2]}; },
          [](T* o, const std::array<float, 3>& v) { std::copy(v.begin(), v.end(), o->background); },
          {[](const std::array<float, 3>& v) {
             for (float c : v) {
               if (!(c >= 0 && c <= 1)) return false;
             }
             return true;
           },
           "each channel must lie in [0, 1]"},
          "colour behind the scene, r,g,b in [0, 1]")
      .Add("plant_ray_fraction", &T::plant_ray_fraction,
           {[](double v) { return v >= 0.0 && v < 1.0; }, "must lie in [0, 1)"},
           "share of each batch drawn from plant pixels (masks); the rest uniform",
           "--plant-ray-fraction")
      .WrittenWhenSet()
      .Add("eval_interval", &T::eval_interval, r::NonNegative<int64_t>(kMaxSteps),
           "steps between held-out evaluations; 0: never", "--eval-interval")
      .Add("eval_rays", &T::eval_rays, r::Positive(1 << 24), "held-out rays per evaluation")
      .Add("early_stop", &T::early_stop, r::Any<bool>(), "stop when held-out PSNR plateaus")
      .Add("early_stop_patience", &T::early_stop_patience, r::Positive(1 << 20),
           "evaluations without improvement before stopping", "--early-stop-patience")
      .Add("early_stop_min_delta_db", &T::early_stop_min_delta_db, r::InRange(0.0, 100.0),
           "improvement smaller than this does not count")
      .Add("heldout_image_eval", &T::heldout_image_eval, r::Any<bool>(),
           "render every held-out view in full at the end")
      .Add("heldout_image_eval_max_samples", &T::heldout_image_eval_max_samples,
           r::InRange(0.0, 1e15), "skip that render when it would take more field samples")
      .Add("snapshot_interval", &T::snapshot_interval, r::Positive<int64_t>(kMaxSteps),
           "steps between in-memory good states (rollback)")
      .Add("max_rollbacks", &T::max_rollbacks, r::NonNegative(1 << 20),
           "NaN/Inf rollbacks before the run is declared diverged")
      .Add("checkpoint_interval", &T::checkpoint_interval, r::NonNegative<int64_t>(kMaxSteps),
           "steps between checkpoints; 0: end only", "--checkpoint-interval")
      .Add("log_interval", &T::log_interval, r::Positive<int64_t>(kMaxSteps),
           "steps between training-log rows / iteration callbacks")
      .AddCheck([](const T& o, std::string* error) {
        std::string sub;
        if (!o.Schedule().IsValid(&sub)) return FailValidation(error, "learning_rate schedule: " + sub);
        if (!o.adam.IsValid(&sub)) return FailValidation(error, "adam: " + sub);
        if (!o.loss.IsValid(&sub)) return FailValidation(error, "loss: " + sub);
        return true;
      });
}

}  // namespace

const OptionTable<TrainOptions>& TrainOptions::Table() {
  static const OptionTable<TrainOptions> table = MakeTable();
  return table;
}

bool TrainOptions::IsValid(std::string* error) const { return Table().IsValid(*this, error); }

LrSchedule TrainOptions::Schedule() const {
  LrSchedule s;
  s.base = learning_rate;
  s.warmup_steps = lr_warmup_steps;
  LrDecayFromName(lr_decay, &s.decay);
  s.decay_start = static_cast<int64_t>(lr_decay_start_fraction * static_cast<double>(iterations));
  s.decay_end = std::max<int64_t>(s.decay_start + 1, iterations);
  s.final_factor = lr_final_factor;
  return s;
}

double TrainOptions::DistortionWeightAt(int64_t step) const {
  if (step < distortion_delay_steps) return 0.0;
  const int64_t into = step - distortion_delay_steps;
  if (into >= distortion_ramp_steps) return lambda_distortion;
  return lambda_distortion * static_cast<double>(into) / static_cast<double>(distortion_ramp_steps);
}

Json TrainOptions::ToJson() const { return Table().ToJson(*this); }

void TrainOptions::UpdateFromJson(const Json& j, const std::string& context) {
  Table().UpdateFromJson(this, j, context, "training option");
}

std::string TerminationName(Termination t) {
  switch (t) {
    case Termination::kIterations: return "iterations";
    case Termination::kTimeBudget: return "time_budget";
    case Termination::kConverged: return "converged";
    case Termination::kUserStop: return "user_stop";
    case Termination::kDiverged: return "diverged";
  }
  return "unknown";
}

std::string TrainSummary::BriefReport() const {
  std::string out = fmt::format(
      "Training ended ({}) after {} iterations ({} this run) in {:.1f} s: {:.1f} it/s, "
      "{:.3g} samples/s. Train PSNR {:.2f} dB",
      TerminationName(termination), iterations, iterations - start_iteration, seconds,
      iterations_per_second, samples_per_second, final_train_psnr);
  if (std::isfinite(heldout_psnr)) {
    out += fmt::format(", held-out PSNR {:.2f} dB (best {:.2f})", heldout_psnr, best_heldout_psnr);
  } else {
    out += ", no held-out views";
  }
  if (std::isfinite(heldout_image_psnr)) {
    out += fmt::format(". Held-out views in full ({}): PSNR {:.2f} dB", heldout_views.size(),
                       heldout_image_psnr);
    out += std::isfinite(heldout_ssim) ? fmt::format(", SSIM {:.4f}", heldout_ssim) : ", SSIM -";
    if (std::isfinite(heldout_psnr_plant)) out += fmt::format(", plant pixels {:.2f} dB", heldout_psnr_plant);
  }
  out += fmt::format(". Occupancy {:.1f} %.", 100.0 * occupied_fraction);
  if (rollbacks > 0) out += fmt::format(" {} NaN/Inf rollback(s).", rollbacks);
  if (!message.empty()) out += " " + message;
  return out;
}

Json TrainSummary::ToJson() const {
  auto finite_or_null = [](double x) { return std::isfinite(x) ? Json(x) : Json(nullptr); };
  Json j;
  j["termination"] = TerminationName(termination);
  j["iterations"] = iterations;
  j["start_iteration"] = start_iteration;
  j["seconds"] = seconds;
  j["final_train_psnr"] = finite_or_null(final_train_psnr);
  j["heldout_psnr"] = finite_or_null(heldout_psnr);
  j["best_heldout_psnr"] = finite_or_null(best_heldout_psnr);
  j["samples_per_second"] = samples_per_second;
  j["iterations_per_second"] = iterations_per_second;
  j["rollbacks"] = rollbacks;
  j["occupied_fraction"] = occupied_fraction;
  j["heldout_image_psnr"] = finite_or_null(heldout_image_psnr);
  j["heldout_ssim"] = finite_or_null(heldout_ssim);
  j["heldout_psnr_plant"] = finite_or_null(heldout_psnr_plant);
  Json views = Json::array();
  for (const ViewMetrics& v : heldout_views) {
    views.push_back({{"view", v.view}, {"name", v.name}, {"psnr", finite_or_null(v.psnr)},
                     {"ssim", finite_or_null(v.ssim)}, {"psnr_plant", finite_or_null(v.psnr_plant)},
                     {"plant_pixels", v.plant_pixels}});
  }
  j["heldout_views"] = views;
  j["message"] = message;
  return j;
}

}  // namespace plantnerf::train
