#include "core/train/train_options.h"

#include <cmath>
#include <functional>
#include <map>

#include <fmt/format.h>

#include "core/util/check.h"

namespace plantnerf::train {
namespace {

bool Fail(std::string* error, const std::string& field, const std::string& why,
          const std::string& value) {
  if (error) *error = value.empty() ? fmt::format("{}: {}", field, why)
                                    : fmt::format("{}: {} (got {})", field, why, value);
  return false;
}

}  // namespace

bool TrainOptions::IsValid(std::string* error) const {
  if (preset.empty()) return Fail(error, "preset", "must name a preset", "\"\"");
  if (iterations <= 0) return Fail(error, "iterations", "must be > 0", std::to_string(iterations));
  if (!(time_budget_s >= 0) || !std::isfinite(time_budget_s)) {
    return Fail(error, "time_budget_s", "must be ≥ 0 seconds", fmt::format("{}", time_budget_s));
  }
  if (batch_rays <= 0 || batch_rays > (1 << 22)) {
    return Fail(error, "batch_rays", "must lie in [1, 4194304]", std::to_string(batch_rays));
  }
  if (threads < 0) return Fail(error, "threads", "must be ≥ 0", std::to_string(threads));
  if (!(learning_rate > 0) || !std::isfinite(learning_rate)) {
    return Fail(error, "learning_rate", "must be a finite number > 0",
                fmt::format("{}", learning_rate));
  }
  std::string sub;
  if (!Schedule().IsValid(&sub)) return Fail(error, "learning_rate schedule", sub, "");
  LrDecay decay;
  if (!LrDecayFromName(lr_decay, &decay)) {
    return Fail(error, "lr_decay", "must be constant, exponential or cosine", lr_decay);
  }
  if (!(lr_decay_start_fraction >= 0 && lr_decay_start_fraction < 1)) {
    return Fail(error, "lr_decay_start_fraction", "must lie in [0, 1)",
                fmt::format("{}", lr_decay_start_fraction));
  }
  if (!adam.IsValid(&sub)) return Fail(error, "adam", sub, "");
  if (!loss.IsValid(&sub)) return Fail(error, "loss", sub, "");
  if (mse_warmup_steps < 0) {
    return Fail(error, "mse_warmup_steps", "must be ≥ 0", std::to_string(mse_warmup_steps));
  }
  if (!(lambda_distortion >= 0) || !std::isfinite(lambda_distortion)) {
    return Fail(error, "lambda_distortion", "must be ≥ 0", fmt::format("{}", lambda_distortion));
  }
  if (distortion_delay_steps < 0) {
    return Fail(error, "distortion_delay_steps", "must be ≥ 0",
                std::to_string(distortion_delay_steps));
  }
  if (distortion_ramp_steps < 0) {
    return Fail(error, "distortion_ramp_steps", "must be ≥ 0",
                std::to_string(distortion_ramp_steps));
  }
  if (!(coarse_loss_weight >= 0) || !std::isfinite(coarse_loss_weight)) {
    return Fail(error, "coarse_loss_weight", "must be ≥ 0", fmt::format("{}", coarse_loss_weight));
  }
  if (!(annealing_fraction > 0 && annealing_fraction <= 1)) {
    return Fail(error, "annealing_fraction", "must lie in (0, 1]",
                fmt::format("{}", annealing_fraction));
  }
  if (occupancy_update_interval <= 0) {
    return Fail(error, "occupancy_update_interval", "must be > 0",
                std::to_string(occupancy_update_interval));
  }
  if (occupancy_warmup_interval < 0) {
    return Fail(error, "occupancy_warmup_interval", "must be ≥ 0 (0: occupancy_update_interval)",
                std::to_string(occupancy_warmup_interval));
  }
  if (!(warmup_march_step_factor >= 1 && warmup_march_step_factor <= 64)) {
    return Fail(error, "warmup_march_step_factor", "must lie in [1, 64]",
                fmt::format("{}", warmup_march_step_factor));
  }
  if (!(bounds_margin >= 0 && bounds_margin <= 2)) {
    return Fail(error, "bounds_margin", "must lie in [0, 2]", fmt::format("{}", bounds_margin));
  }
  for (float c : background) {
    if (!(c >= 0 && c <= 1)) {
      return Fail(error, "background", "each channel must lie in [0, 1]", fmt::format("{}", c));
    }
  }
  if (eval_interval < 0) return Fail(error, "eval_interval", "must be ≥ 0", std::to_string(eval_interval));
  if (eval_rays <= 0) return Fail(error, "eval_rays", "must be > 0", std::to_string(eval_rays));
  if (early_stop_patience <= 0) {
    return Fail(error, "early_stop_patience", "must be > 0", std::to_string(early_stop_patience));
  }
  if (!(early_stop_min_delta_db >= 0)) {
    return Fail(error, "early_stop_min_delta_db", "must be ≥ 0",
                fmt::format("{}", early_stop_min_delta_db));
  }
  if (!(heldout_image_eval_max_samples >= 0)) {
    return Fail(error, "heldout_image_eval_max_samples", "must be ≥ 0",
                fmt::format("{}", heldout_image_eval_max_samples));
  }
  if (snapshot_interval <= 0) {
    return Fail(error, "snapshot_interval", "must be > 0", std::to_string(snapshot_interval));
  }
  if (max_rollbacks < 0) return Fail(error, "max_rollbacks", "must be ≥ 0", std::to_string(max_rollbacks));
  if (checkpoint_interval < 0) {
    return Fail(error, "checkpoint_interval", "must be ≥ 0", std::to_string(checkpoint_interval));
  }
  if (log_interval <= 0) return Fail(error, "log_interval", "must be > 0", std::to_string(log_interval));
  return true;
}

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

Json TrainOptions::ToJson() const {
  Json j;
  j["preset"] = preset;
  j["iterations"] = iterations;
  j["time_budget_s"] = time_budget_s;
  j["batch_rays"] = batch_rays;
  j["seed"] = seed;
  j["threads"] = threads;
  j["learning_rate"] = learning_rate;
  j["lr_warmup_steps"] = lr_warmup_steps;
  j["lr_decay"] = lr_decay;
  j["lr_decay_start_fraction"] = lr_decay_start_fraction;
  j["lr_final_factor"] = lr_final_factor;
  j["adam_beta1"] = adam.beta1;
  j["adam_beta2"] = adam.beta2;
  j["adam_epsilon"] = adam.epsilon;
  j["weight_decay"] = adam.weight_decay;
  j["decoupled_weight_decay"] = adam.decoupled_weight_decay;
  j["loss"] = std::string(LossKindName(loss.kind));
  j["beta_nll_exponent"] = loss.beta_nll_exponent;
  j["min_beta"] = loss.min_beta;
  j["mse_warmup_steps"] = mse_warmup_steps;
  j["lambda_distortion"] = lambda_distortion;
  j["distortion_delay_steps"] = distortion_delay_steps;
  j["distortion_ramp_steps"] = distortion_ramp_steps;
  j["coarse_loss_weight"] = coarse_loss_weight;
  j["frequency_annealing"] = frequency_annealing;
  j["annealing_fraction"] = annealing_fraction;
  j["occupancy_update_interval"] = occupancy_update_interval;
  j["occupancy_warmup_interval"] = occupancy_warmup_interval;
  j["warmup_march_step_factor"] = warmup_march_step_factor;
  j["bounds_margin"] = bounds_margin;
  j["auto_capacity"] = auto_capacity;
  j["background"] = {background[0], background[1], background[2]};
  j["eval_interval"] = eval_interval;
  j["eval_rays"] = eval_rays;
  j["early_stop"] = early_stop;
  j["early_stop_patience"] = early_stop_patience;
  j["early_stop_min_delta_db"] = early_stop_min_delta_db;
  j["heldout_image_eval"] = heldout_image_eval;
  j["heldout_image_eval_max_samples"] = heldout_image_eval_max_samples;
  j["snapshot_interval"] = snapshot_interval;
  j["max_rollbacks"] = max_rollbacks;
  j["checkpoint_interval"] = checkpoint_interval;
  j["log_interval"] = log_interval;
  return j;
}

void TrainOptions::UpdateFromJson(const Json& j, const std::string& context) {
  if (j.is_null()) return;
  if (!j.is_object()) throw UserError(context, "must be a JSON object", DescribeJson(j), "an object");
  using Setter = std::function<void(const std::string& key)>;
  auto num = [&](const std::string& key) { return JsonGetFinite(j, key, context); };
  auto integer = [&](const std::string& key) {
    return JsonGet<int64_t>(j, key, context, "an integer");
  };
  auto boolean = [&](const std::string& key) { return JsonGet<bool>(j, key, context, "true or false"); };
  auto str = [&](const std::string& key) { return JsonGet<std::string>(j, key, context, "a string"); };
  const std::map<std::string, Setter> setters = {
      {"preset", [&](const std::string& k) { preset = str(k); }},
      {"iterations", [&](const std::string& k) { iterations = integer(k); }},
      {"time_budget_s", [&](const std::string& k) { time_budget_s = num(k); }},
      {"batch_rays", [&](const std::string& k) { batch_rays = static_cast<int>(integer(k)); }},
      {"seed", [&](const std::string& k) { seed = JsonGet<uint64_t>(j, k, context, "an unsigned integer"); }},
      {"threads", [&](const std::string& k) { threads = static_cast<int>(integer(k)); }},
      {"learning_rate", [&](const std::string& k) { learning_rate = num(k); }},
      {"lr_warmup_steps", [&](const std::string& k) { lr_warmup_steps = integer(k); }},
      {"lr_decay", [&](const std::string& k) { lr_decay = str(k); }},
      {"lr_decay_start_fraction", [&](const std::string& k) { lr_decay_start_fraction = num(k); }},
      {"lr_final_factor", [&](const std::string& k) { lr_final_factor = num(k); }},
      {"adam_beta1", [&](const std::string& k) { adam.beta1 = num(k); }},
      {"adam_beta2", [&](const std::string& k) { adam.beta2 = num(k); }},
      {"adam_epsilon", [&](const std::string& k) { adam.epsilon = num(k); }},
      {"weight_decay", [&](const std::string& k) { adam.weight_decay = num(k); }},
      {"decoupled_weight_decay", [&](const std::string& k) { adam.decoupled_weight_decay = boolean(k); }},
      {"loss", [&](const std::string& k) {
         const std::string name = str(k);
         const auto kind = LossKindFromName(name);
         if (!kind) throw UserError(context + ": loss", "unknown loss", name, "nll, beta_nll or mse");
         loss.kind = *kind;
       }},
      {"beta_nll_exponent", [&](const std::string& k) { loss.beta_nll_exponent = num(k); }},
      {"min_beta", [&](const std::string& k) { loss.min_beta = num(k); }},
      {"mse_warmup_steps", [&](const std::string& k) { mse_warmup_steps = integer(k); }},
      {"lambda_distortion", [&](const std::string& k) { lambda_distortion = num(k); }},
      {"distortion_delay_steps", [&](const std::string& k) { distortion_delay_steps = integer(k); }},
      {"distortion_ramp_steps", [&](const std::string& k) { distortion_ramp_steps = integer(k); }},
      {"coarse_loss_weight", [&](const std::string& k) { coarse_loss_weight = num(k); }},
      {"frequency_annealing", [&](const std::string& k) { frequency_annealing = boolean(k); }},
      {"annealing_fraction", [&](const std::string& k) { annealing_fraction = num(k); }},
      {"occupancy_update_interval", [&](const std::string& k) { occupancy_update_interval = static_cast<int>(integer(k)); }},
      {"occupancy_warmup_interval", [&](const std::string& k) { occupancy_warmup_interval = static_cast<int>(integer(k)); }},
      {"warmup_march_step_factor", [&](const std::string& k) { warmup_march_step_factor = num(k); }},
      {"bounds_margin", [&](const std::string& k) { bounds_margin = num(k); }},
      {"auto_capacity", [&](const std::string& k) { auto_capacity = boolean(k); }},
      {"background", [&](const std::string& k) {
         const auto v = JsonGet<std::vector<double>>(j, k, context, "an array of 3 numbers");
         if (v.size() != 3) {
           throw UserError(context + ": background", "wrong length", std::to_string(v.size()), "3 numbers");
         }
         for (int c = 0; c < 3; ++c) background[c] = static_cast<float>(v[c]);
       }},
      {"eval_interval", [&](const std::string& k) { eval_interval = integer(k); }},
      {"eval_rays", [&](const std::string& k) { eval_rays = static_cast<int>(integer(k)); }},
      {"early_stop", [&](const std::string& k) { early_stop = boolean(k); }},
      {"early_stop_patience", [&](const std::string& k) { early_stop_patience = static_cast<int>(integer(k)); }},
      {"early_stop_min_delta_db", [&](const std::string& k) { early_stop_min_delta_db = num(k); }},
      {"heldout_image_eval", [&](const std::string& k) { heldout_image_eval = boolean(k); }},
      {"heldout_image_eval_max_samples", [&](const std::string& k) { heldout_image_eval_max_samples = num(k); }},
      {"snapshot_interval", [&](const std::string& k) { snapshot_interval = integer(k); }},
      {"max_rollbacks", [&](const std::string& k) { max_rollbacks = static_cast<int>(integer(k)); }},
      {"checkpoint_interval", [&](const std::string& k) { checkpoint_interval = integer(k); }},
      {"log_interval", [&](const std::string& k) { log_interval = integer(k); }},
  };
  for (auto it = j.begin(); it != j.end(); ++it) {
    const auto setter = setters.find(it.key());
    if (setter == setters.end()) {
      throw UserError(context, "unknown training option \"" + it.key() + "\"", DescribeJson(it.value()),
                      "a TrainOptions field (see core/train/train_options.h)");
    }
    setter->second(it.key());
  }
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
  Json views = Json::array();
  for (const ViewMetrics& v : heldout_views) {
    views.push_back({{"view", v.view}, {"name", v.name}, {"psnr", finite_or_null(v.psnr)},
                     {"ssim", finite_or_null(v.ssim)}});
  }
  j["heldout_views"] = views;
  j["message"] = message;
  return j;
}

}  // namespace plantnerf::train
