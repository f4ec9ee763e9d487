// One training step on a batch of world rays: sampling → field → compositing → loss, and the
// backward pass into the field's parameter gradients. Both presets go through here (march and
// hierarchical, as core/model/ray_renderer.h renders them).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "core/field/field.h"
#include "core/model/ray_renderer.h"
#include "core/train/losses.h"
#include "core/volume/compositing.h"
#include "core/volume/sampling.h"
#include "core/util/threads.h"

namespace plantnerf::train {

// Loss settings of one step.
struct StepLoss {
  LossOptions photometric;          // the loss of the (fine) colour
  double lambda_distortion = 0.0;   // weight of the distortion loss
  double coarse_weight = 1.0;       // hierarchical: weight of the coarse network's MSE
};

// What one step measured.
struct StepResult {
  double loss = 0;          // photometric + λ·distortion (+ coarse)
  double mse = 0;           // of the fine colour, for the training PSNR
  double distortion = 0;    // the distortion loss (before λ)
  int64_t num_samples = 0;  // field samples (fine + coarse)
  bool finite = true;       // loss and every per-sample gradient finite
};

// Buffers of the training step, reused across steps (they grow and never shrink).
class TrainStep {
 public:
  explicit TrainStep(const model::ModelView& model);

  // Forward + backward of one batch: ACCUMULATES parameter gradients into the field(s) (the
  // caller zeroes them and runs the optimiser). Sampling jitter and dropout masks come from
  // `step_seed`. When the result is not finite the field's gradients must be discarded.
  // `background_per_ray` (n×3, or null for the model's one colour) is what each ray sees
  // behind the scene.
  StepResult Run(const float* origins_in_world, const float* directions_in_world,
                 const float* target_rgb, int64_t n, const StepLoss& loss, uint64_t step_seed,
                 ThreadPool* pool, const float* background_per_ray = nullptr);

  // Mean samples per ray of the last step.
  double SamplesPerRay() const { return samples_per_ray_; }

  // March step of the next steps = the model's step_size × scale (≥ 1; max_step_size grows with
  // it when smaller). 1 restores the model's sampling. March mode only.
  void SetMarchStepScale(float scale);

 private:
  double RunStage(Field* field, const RaySamples& samples, const float* target_rgb, int64_t n,
                  const LossOptions& loss, double lambda_distortion, double weight,
                  uint64_t dropout_seed, ThreadPool* pool, StepResult* result,
                  std::vector<float>* weights_out);

  model::ModelView model_;
  RaySamples coarse_samples_, samples_;
  std::unique_ptr<FieldWorkspace> ws_, coarse_ws_;
  FieldOutput field_out_;
  RayOutput ray_out_;
  SampleGrad sample_grad_;
  std::vector<float> d_rgb_, d_u_al_, d_weights_, coarse_weights_;
  double samples_per_ray_ = 0;
  MarchOptions base_march_{.step_size = 0.0f};  // the model's march options (SetMarchStepScale)
};

}  // namespace plantnerf::train
