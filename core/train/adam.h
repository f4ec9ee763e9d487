// Adam (Kingma & Ba 2015) over the parameter blocks of a field, with a lazy/sparse variant for
// hash tables, and the learning-rate schedule.
//
// Dense blocks: every element is updated each step:
//   m ← β1 m + (1−β1) g,  v ← β2 v + (1−β2) g²,
//   p ← p − lr · (m / (1−β1^t)) / (sqrt(v / (1−β2^t)) + ε)        (t = step count, from 1)
// Sparse (lazy) blocks, `sparse = true`: only the rows listed in `touched_rows` are updated
// (moments and values, with the same global t for bias correction); untouched rows keep their
// values AND their moments unchanged (their moments are not decayed), as in TensorFlow's
// LazyAdam. When every row is touched every step this equals the dense update bit for bit.
// Rows must be listed at most once per step.
//
// Weight decay (if > 0) is either L2 (g ← g + λ p, before the moments; the classic Adam form) or
// decoupled (AdamW: p ← p − lr λ p after the Adam step); it applies only to updated elements.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/field/field.h"
#include "core/util/threads.h"

namespace plantnerf::train {

// Hyper-parameters of Adam.
struct AdamOptions {
  double beta1 = 0.9;                 // first-moment decay
  double beta2 = 0.99;                // second-moment decay (instant-ngp uses 0.99)
  double epsilon = 1e-15;             // added to sqrt(v̂) (instant-ngp: 1e-15; PyTorch: 1e-8)
  double weight_decay = 0.0;          // λ ≥ 0 for blocks that set none; 0 disables it
  bool decoupled_weight_decay = true; // true: AdamW; false: L2 added to the gradient

  // Checks 0 ≤ β1, β2 < 1, ε > 0, λ ≥ 0 (all finite).
  bool IsValid(std::string* error) const;
};

// One block of parameters as the optimiser sees it: values and gradients of `size` floats,
// row-major rows of `row_size` floats. For a sparse block only the listed rows are read/updated.
struct ParamView {
  std::string name;                         // for messages and checkpoints
  float* values = nullptr;                  // size floats, updated in place
  const float* grads = nullptr;             // size floats, ∂L/∂values
  size_t size = 0;                          // number of floats
  bool sparse = false;                      // lazy update of touched rows only
  int row_size = 1;                         // floats per row (sparse blocks)
  std::span<const uint32_t> touched_rows;   // rows with a gradient this step (sparse blocks)
  double lr_scale = 1.0;                    // per-block factor on the learning rate
  double weight_decay = -1.0;               // this block's λ; < 0: AdamOptions::weight_decay
};

// Views of a field's parameter blocks (core/field/field.h) for Adam::Step: values, grads,
// sparsity, touched rows, the block's learning-rate scale and its weight decay (a block
// weight_decay of 0 means "use the optimiser's").
std::vector<ParamView> MakeParamViews(const std::vector<ParameterBlock*>& blocks);

// The optimiser state: one (m, v) pair per block, plus the step count.
class Adam {
 public:
  // Throws InvariantError when the options are invalid.
  explicit Adam(const AdamOptions& options);

  // One update of every block with learning rate `lr`. On the first call the moments are sized
  // to the blocks (zero); later calls must pass blocks of the same sizes in the same order.
  // Work is split over `pool` (may be null) in fixed chunks: the result does not depend on the
  // thread count. Increments step().
  void Step(std::span<const ParamView> blocks, double lr, ThreadPool* pool = nullptr);

  // Number of Step() calls so far (t of the bias correction after the last step).
  int64_t step() const { return step_; }
  // The options.
  const AdamOptions& options() const { return options_; }

  // State for checkpoints: the first and second moments of block i.
  const std::vector<std::vector<float>>& first_moments() const { return m_; }
  const std::vector<std::vector<float>>& second_moments() const { return v_; }
  // Restores the state (step and moments) saved from another Adam with the same blocks.
  void SetState(int64_t step, std::vector<std::vector<float>> m, std::vector<std::vector<float>> v);

 private:
  AdamOptions options_;
  int64_t step_ = 0;
  std::vector<std::vector<float>> m_;
  std::vector<std::vector<float>> v_;
};

// How the learning rate decays after the warm-up.
enum class LrDecay {
  kConstant,     // stays at the base rate
  kExponential,  // base · final_factor^((t − decay_start)/(decay_end − decay_start))
  kCosine,       // base · (f + (1 − f)(1 + cos(π u))/2), u = (t − decay_start)/(decay_end − decay_start)
};

// A learning-rate schedule: linear warm-up from warmup_start_factor·base to base over
// warmup_steps, then the decay between decay_start and decay_end (held at the final value after).
struct LrSchedule {
  double base = 1e-2;               // the peak learning rate
  int64_t warmup_steps = 0;         // 0: no warm-up
  double warmup_start_factor = 0.01;// rate at step 0 as a fraction of base
  LrDecay decay = LrDecay::kExponential;  // shape of the decay
  int64_t decay_start = 0;          // step where the decay begins (≥ warmup_steps is sensible)
  int64_t decay_end = 1;            // step where the rate reaches base·final_factor
  double final_factor = 0.1;        // the rate at decay_end as a fraction of base

  // Learning rate for the update that makes step `step` (0-based).
  double At(int64_t step) const;
  // Checks base > 0, factors in (0, 1], decay_end > decay_start ≥ 0, warmup_steps ≥ 0.
  bool IsValid(std::string* error) const;
};

// "constant", "exponential", "cosine"; and back (nullopt-like: returns false on unknown names).
std::string LrDecayName(LrDecay decay);
bool LrDecayFromName(const std::string& name, LrDecay* decay);

}  // namespace plantnerf::train
