#include "core/train/adam.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/field/huge_pages.h"
#include "core/util/check.h"

namespace plantnerf::train {
namespace {

// The scalar Adam update of one element, shared by the dense and the sparse path so both give
// identical bits.
struct ElementUpdate {
  float beta1, beta2, one_minus_beta1, one_minus_beta2;
  float step_size;     // lr / (1 − β1^t)
  float inv_bias2;     // 1 / (1 − β2^t)
  float epsilon;
  float l2;            // λ when the decay is L2, else 0
  float decoupled;     // lr·λ when the decay is decoupled, else 0

  inline void Apply(float* p, float g, float* m, float* v) const {
    g += l2 * *p;
    *m = beta1 * *m + one_minus_beta1 * g;
    *v = beta2 * *v + one_minus_beta2 * g * g;
    const float denom = std::sqrt(*v * inv_bias2) + epsilon;
    *p -= step_size * *m / denom + decoupled * *p;
  }
};

}  // namespace

bool AdamOptions::IsValid(std::string* error) const {
  if (!(beta1 >= 0 && beta1 < 1)) return FailValidation(error, "adam beta1 must lie in [0, 1)");
  if (!(beta2 >= 0 && beta2 < 1)) return FailValidation(error, "adam beta2 must lie in [0, 1)");
  if (!(epsilon > 0) || !std::isfinite(epsilon)) return FailValidation(error, "adam epsilon must be > 0");
  if (!(weight_decay >= 0) || !std::isfinite(weight_decay)) {
    return FailValidation(error, "adam weight_decay must be ≥ 0");
  }
  return true;
}

Adam::Adam(const AdamOptions& options) : options_(options) {
  std::string error;
  THROW_CHECK_MSG(options_.IsValid(&error), "{}", error);
}

void Adam::SetState(int64_t step, std::vector<std::vector<float>> m,
                    std::vector<std::vector<float>> v) {
  THROW_CHECK_GE(step, 0);
  THROW_CHECK_EQ(m.size(), v.size());
  step_ = step;
  // Copies into huge-page backed buffers (the moments of a hash table are tens of MiB, read at
  // scattered rows every step).
  auto adopt = [](const std::vector<float>& from, std::vector<float>* to) {
    AssignHugePages(to, from.size());
    std::copy(from.begin(), from.end(), to->begin());
  };
  m_.resize(m.size());
  v_.resize(v.size());
  for (size_t b = 0; b < m.size(); ++b) {
    adopt(m[b], &m_[b]);
    adopt(v[b], &v_[b]);
  }
}

void Adam::Step(std::span<const ParamView> blocks, double lr, ThreadPool* pool) {
  THROW_CHECK_MSG(std::isfinite(lr) && lr >= 0, "learning rate {}", lr);
  if (m_.empty()) {
    m_.resize(blocks.size());
    v_.resize(blocks.size());
    for (size_t b = 0; b < blocks.size(); ++b) {
      AssignHugePages(&m_[b], blocks[b].size);
      AssignHugePages(&v_[b], blocks[b].size);
    }
  }
  THROW_CHECK_EQ(m_.size(), blocks.size());
  ++step_;
  const double bias1 = 1.0 - std::pow(options_.beta1, static_cast<double>(step_));
  const double bias2 = 1.0 - std::pow(options_.beta2, static_cast<double>(step_));
  for (size_t b = 0; b < blocks.size(); ++b) {
    const ParamView& block = blocks[b];
    THROW_CHECK_MSG(m_[b].size() == block.size, "block {} has {} values, the optimiser {}",
                    block.name, block.size, m_[b].size());
    const double block_lr = lr * block.lr_scale;
    const double wd = block.weight_decay >= 0 ? block.weight_decay : options_.weight_decay;
    ElementUpdate u;
    u.beta1 = static_cast<float>(options_.beta1);
    u.beta2 = static_cast<float>(options_.beta2);
    u.one_minus_beta1 = static_cast<float>(1.0 - options_.beta1);
    u.one_minus_beta2 = static_cast<float>(1.0 - options_.beta2);
    u.step_size = static_cast<float>(block_lr / bias1);
    u.inv_bias2 = static_cast<float>(1.0 / bias2);
    u.epsilon = static_cast<float>(options_.epsilon);
    u.l2 = options_.decoupled_weight_decay ? 0.0f : static_cast<float>(wd);
    u.decoupled = options_.decoupled_weight_decay ? static_cast<float>(block_lr * wd) : 0.0f;
    float* p = block.values;
    const float* g = block.grads;
    float* m = m_[b].data();
    float* v = v_[b].data();
    if (!block.sparse) {
      auto dense = [&](int64_t begin, int64_t end, int) {
        for (int64_t i = begin; i < end; ++i) u.Apply(p + i, g[i], m + i, v + i);
      };
      if (pool && block.size > 65536) {
        pool->ParallelFor(0, static_cast<int64_t>(block.size), dense);
      } else {
        dense(0, static_cast<int64_t>(block.size), 0);
      }
      continue;
    }
    THROW_CHECK_GT(block.row_size, 0);
    const size_t rows = block.size / static_cast<size_t>(block.row_size);
    const int rs = block.row_size;
    auto sparse = [&](int64_t begin, int64_t end, int) {
      for (int64_t k = begin; k < end; ++k) {
        const size_t row = block.touched_rows[static_cast<size_t>(k)];
        THROW_CHECK_LT(row, rows);
        const size_t base = row * static_cast<size_t>(rs);
        for (int j = 0; j < rs; ++j) {
          u.Apply(p + base + j, g[base + j], m + base + j, v + base + j);
        }
      }
    };
    const int64_t n = static_cast<int64_t>(block.touched_rows.size());
    if (pool && n > 16384) {
      pool->ParallelFor(0, n, sparse);
    } else {
      sparse(0, n, 0);
    }
  }
}

std::vector<ParamView> MakeParamViews(const std::vector<ParameterBlock*>& blocks) {
  std::vector<ParamView> views;
  views.reserve(blocks.size());
  for (ParameterBlock* block : blocks) {
    THROW_CHECK_EQ(block->values.size(), block->grads.size());
    ParamView view;
    view.name = block->name;
    view.values = block->values.data();
    view.grads = block->grads.data();
    view.size = block->values.size();
    view.sparse = block->sparse;
    view.row_size = block->row_size;
    view.touched_rows = block->touched_rows;
    view.lr_scale = block->learning_rate_scale;
    view.weight_decay = block->weight_decay > 0 ? block->weight_decay : -1.0;
    views.push_back(std::move(view));
  }
  return views;
}

double LrSchedule::At(int64_t step) const {
  if (step < 0) step = 0;
  double factor = 1.0;
  if (warmup_steps > 0 && step < warmup_steps) {
    const double u = static_cast<double>(step) / static_cast<double>(warmup_steps);
    factor = warmup_start_factor + (1.0 - warmup_start_factor) * u;
  }
  if (decay != LrDecay::kConstant && step > decay_start) {
    const double u = std::min(1.0, static_cast<double>(step - decay_start) /
                                       static_cast<double>(decay_end - decay_start));
    if (decay == LrDecay::kExponential) {
      factor *= std::pow(final_factor, u);
    } else {
      factor *= final_factor + (1.0 - final_factor) * 0.5 * (1.0 + std::cos(std::numbers::pi * u));
    }
  }
  return base * factor;
}

bool LrSchedule::IsValid(std::string* error) const {
  if (!(base > 0) || !std::isfinite(base)) return FailValidation(error, "learning rate must be > 0");
  if (warmup_steps < 0) return FailValidation(error, "lr warm-up steps must be ≥ 0");
  if (!(warmup_start_factor > 0 && warmup_start_factor <= 1)) {
    return FailValidation(error, "lr warm-up start factor must lie in (0, 1]");
  }
  if (!(final_factor > 0 && final_factor <= 1)) {
    return FailValidation(error, "lr final factor must lie in (0, 1]");
  }
  if (decay_start < 0 || decay_end <= decay_start) {
    return FailValidation(error, "lr decay needs 0 ≤ decay_start < decay_end");
  }
  return true;
}

std::string LrDecayName(LrDecay decay) {
  switch (decay) {
    case LrDecay::kConstant: return "constant";
    case LrDecay::kExponential: return "exponential";
    case LrDecay::kCosine: return "cosine";
  }
  return "unknown";
}

bool LrDecayFromName(const std::string& name, LrDecay* decay) {
  for (LrDecay d : {LrDecay::kConstant, LrDecay::kExponential, LrDecay::kCosine}) {
    if (LrDecayName(d) == name) {
      *decay = d;
      return true;
    }
  }
  return false;
}

}  // namespace plantnerf::train
