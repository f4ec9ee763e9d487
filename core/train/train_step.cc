#include "core/train/train_step.h"

#include <algorithm>
#include <cmath>

#include "core/util/check.h"
#include "core/util/rng.h"

namespace plantnerf::train {
namespace {

bool AllFinite(const std::vector<float>& v) {
  for (float x : v) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

}  // namespace

void TrainStep::SetMarchStepScale(float scale) {
  THROW_CHECK_MSG(scale >= 1.0f, "march step scale {}", scale);
  if (base_march_.step_size <= 0.0f) base_march_ = model_.sampling.march;
  MarchOptions m = base_march_;
  m.step_size = base_march_.step_size * scale;
  m.max_step_size = std::max(base_march_.max_step_size, m.step_size);
  model_.sampling.march = m;
}

TrainStep::TrainStep(const model::ModelView& model) : model_(model) {
  THROW_CHECK(model_.field != nullptr);
  ws_ = model_.field->MakeWorkspace();
  if (model_.sampling.Hierarchical()) {
    THROW_CHECK(model_.coarse_field != nullptr);
    coarse_ws_ = model_.coarse_field->MakeWorkspace();
  }
}

double TrainStep::RunStage(Field* field, const RaySamples& samples, const float* target_rgb,
                           int64_t n, const LossOptions& loss, double lambda_distortion,
                           double weight, uint64_t dropout_seed, ThreadPool* pool,
                           StepResult* result, std::vector<float>* weights_out) {
  FieldWorkspace* ws = field == model_.field ? ws_.get() : coarse_ws_.get();
  model::ForwardSamples(field, samples, DropoutMode::PerSample(dropout_seed), &field_out_, ws);
  const CompositeInput in = model::MakeCompositeInput(model_, samples, field_out_);
  CompositeForward(in, &ray_out_, pool);
  d_rgb_.resize(3 * n);
  d_u_al_.resize(n);
  const auto value = EvaluateLoss<float>(loss, ray_out_.rgb, {target_rgb, static_cast<size_t>(3 * n)},
                                         ray_out_.u_al, d_rgb_, d_u_al_);
  const float w = static_cast<float>(weight);
  for (float& g : d_rgb_) g *= w;
  for (float& g : d_u_al_) g *= w;
  double total = weight * value.value;
  CompositeGrad grad;
  grad.d_rgb = d_rgb_.data();
  grad.d_u_al = d_u_al_.data();
  if (lambda_distortion > 0) {
    const double distortion = DistortionLoss(samples.offsets.data(), n, ray_out_.weights.data(),
                                             samples.t_start.data(), samples.t_end.data(), true,
                                             &d_weights_);
    const float s = static_cast<float>(lambda_distortion * weight);
    for (float& g : d_weights_) g *= s;
    grad.d_weights = d_weights_.data();
    total += lambda_distortion * weight * distortion;
    result->distortion = distortion;
  }
  if (weights_out) *weights_out = ray_out_.weights;
  if (field == model_.field) result->mse = value.mse;
  const int64_t ns = samples.NumSamples();
  result->num_samples += ns;
  if (!std::isfinite(total)) {
    result->finite = false;
    return total;
  }
  if (ns == 0) return total;
  CompositeBackward(in, ray_out_, grad, &sample_grad_, pool);
  if (!AllFinite(sample_grad_.d_sigma) || !AllFinite(sample_grad_.d_rgb) ||
      !AllFinite(sample_grad_.d_beta)) {
    result->finite = false;
    return total;
  }
  field->Backward(sample_grad_.d_sigma.data(), sample_grad_.d_rgb.data(),
                  sample_grad_.d_beta.data(), ws);
  return total;
}

StepResult TrainStep::Run(const float* origins_in_world, const float* directions_in_world,
                          const float* target_rgb, int64_t n, const StepLoss& loss,
                          uint64_t step_seed, ThreadPool* pool, const float* background_per_ray) {
  model_.background_per_ray = background_per_ray;  // this step's rays only
  StepResult result;
  if (model_.sampling.Hierarchical()) {
    SampleStratified(origins_in_world, directions_in_world, n, model_.box,
                     model_.sampling.coarse_samples, true, DeriveSeed(step_seed, 1),
                     &coarse_samples_, pool);
    LossOptions coarse_loss = loss.photometric;
    coarse_loss.kind = LossKind::kMse;
    result.loss += RunStage(model_.coarse_field, coarse_samples_, target_rgb, n, coarse_loss, 0.0,
                            loss.coarse_weight, DeriveSeed(step_seed, 2), pool, &result,
                            &coarse_weights_);
    if (!result.finite) return result;
    SampleImportance(coarse_samples_, coarse_weights_.data(), model_.sampling.fine_samples, true,
                     DeriveSeed(step_seed, 3), &samples_, pool);
  } else {
    MarchRays(origins_in_world, directions_in_world, n, model_.box, model_.grid,
              model_.sampling.march, DeriveSeed(step_seed, 1), &samples_, pool);
  }
  result.loss += RunStage(model_.field, samples_, target_rgb, n, loss.photometric,
                          loss.lambda_distortion, 1.0, DeriveSeed(step_seed, 4), pool, &result,
                          nullptr);
  samples_per_ray_ = n > 0 ? static_cast<double>(samples_.NumSamples()) / n : 0.0;
  if (!std::isfinite(result.loss)) result.finite = false;
  return result;
}

}  // namespace plantnerf::train
