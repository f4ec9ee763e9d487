// The dual-head field's multi-pass inference path (MultiPassEvaluator): the position encoding
// (hash grid or frequencies) and the direction encoding of every sample are computed once, and
// each MC-Dropout pass runs only the trunk and colour MLPs with its own masks. The numbers are
// the ones DualHeadField::Forward gives for the same samples and dropout mode.
#include <algorithm>
#include <memory>
#include <vector>

#include "core/field/dual_head_field.h"
#include "core/field/encoding.h"
#include "core/field/field_math.h"
#include "core/field/mlp.h"
#include "core/util/check.h"
#include "core/util/threads.h"

namespace plantnerf {

using field_math::Parallel;
using field_math::SafeDirection;
using field_math::Sigmoid;

// See the file comment.
class DualHeadMultiPass : public MultiPassEvaluator {
 public:
  DualHeadMultiPass(DualHeadField* field, ThreadPool* pool) : field_(field), pool_(pool) {
    const DualHeadConfig& cfg = field_->config();
    enc_dim_ = field_->EncodingDim();
    if (!cfg.direction_sh) {
      dir_freq_ = std::make_unique<FrequencyEncoding>(3, cfg.direction_frequencies, true);
      dir_dim_ = dir_freq_->OutputDim();
    } else {
      dir_dim_ = 16;
    }
    out_dim_ = cfg.trunk.output_dim;
    color_in_ = cfg.color.input_dim;
    THROW_CHECK_EQ(color_in_, field_->geo_dim_ + dir_dim_);
    scratch_.resize(pool_ ? pool_->num_threads() : 1);
  }

  void Encode(const float* positions, const float* directions, int64_t n) override {
    THROW_CHECK_GE(n, 0);
    n_ = n;
    enc_.resize(n * enc_dim_);
    dir_enc_.resize(n * dir_dim_);
    Parallel(pool_, n, [&](int64_t begin, int64_t end, int thread) {
      constexpr int64_t kChunk = DualHeadField::kChunk;
      std::vector<float>& pos = scratch_[thread].pos;
      std::vector<float>& dirs = scratch_[thread].dirs;
      pos.resize(3 * kChunk);
      dirs.resize(3 * kChunk);
      for (int64_t s0 = begin; s0 < end; s0 += kChunk) {
        const int64_t c = std::min(kChunk, end - s0);
        for (int64_t i = 0; i < 3 * c; ++i) {
          const float v = positions[3 * s0 + i];
          pos[i] = v >= 0.0f ? (v <= 1.0f ? v : 1.0f) : 0.0f;  // NaN → 0, as the field
        }
        float* enc = enc_.data() + s0 * enc_dim_;
        if (field_->hash_grid() != nullptr) {
          field_->hash_grid()->Forward(pos.data(), c, enc);
        } else {
          for (int64_t i = 0; i < 3 * c; ++i) pos[i] = 2.0f * pos[i] - 1.0f;
          field_->position_encoding()->Forward(pos.data(), c, enc);
        }
        for (int64_t r = 0; r < c; ++r) {
          SafeDirection(directions + 3 * (s0 + r), dirs.data() + 3 * r);
        }
        float* de = dir_enc_.data() + s0 * dir_dim_;
        if (dir_freq_) {
          dir_freq_->Forward(dirs.data(), c, de);
        } else {
          SphericalHarmonics16(dirs.data(), c, de);
        }
      }
    });
  }

  void RunPass(const DropoutMode& mode, FieldOutput* out) override {
    const DualHeadConfig& cfg = field_->config();
    const DropoutMasks trunk_masks = field_->trunk().Prepare(mode);
    const DropoutMasks color_masks = field_->color_mlp().Prepare(mode);
    const int64_t ns = n_;
    out->Resize(ns);
    const int nt = cfg.trunk.num_hidden_layers, nc = cfg.color.num_hidden_layers;
    const int H = cfg.trunk.hidden_dim, Hc = cfg.color.hidden_dim;
    const int geo_begin = field_->geo_begin_, geo_dim = field_->geo_dim_;
    Parallel(pool_, ns, [&](int64_t begin, int64_t end, int thread) {
      constexpr int64_t kChunk = DualHeadField::kChunk;
      Scratch& s = scratch_[thread];
      s.trunk_hidden.resize(nt);
      s.color_hidden.resize(nc);
      std::vector<float*> th(nt), ch(nc);
      for (int l = 0; l < nt; ++l) s.trunk_hidden[l].resize(kChunk * H), th[l] = s.trunk_hidden[l].data();
      for (int l = 0; l < nc; ++l) s.color_hidden[l].resize(kChunk * Hc), ch[l] = s.color_hidden[l].data();
      s.tout.resize(kChunk * out_dim_);
      s.cin.resize(kChunk * color_in_);
      s.rgb.resize(kChunk * 3);
      for (int64_t s0 = begin; s0 < end; s0 += kChunk) {
        const int64_t c = std::min(kChunk, end - s0);
        field_->trunk().Forward(enc_.data() + s0 * enc_dim_, c, trunk_masks, s0, th.data(),
                                s.tout.data());
        for (int64_t r = 0; r < c; ++r) {
          std::copy_n(s.tout.data() + r * out_dim_ + geo_begin, geo_dim,
                      s.cin.data() + r * color_in_);
          std::copy_n(dir_enc_.data() + (s0 + r) * dir_dim_, dir_dim_,
                      s.cin.data() + r * color_in_ + geo_dim);
        }
        field_->color_mlp().Forward(s.cin.data(), c, color_masks, s0, ch.data(), s.rgb.data());
        for (int64_t r = 0; r < c; ++r) {
          for (int k = 0; k < 3; ++k) {
            const float v = s.rgb[3 * r + k];
            out->rgb[3 * (s0 + r) + k] = v == v ? Sigmoid(v) : 0.5f;
          }
          field_->TrunkHeads(s.tout.data() + r * out_dim_, &out->sigma[s0 + r], &out->beta[s0 + r]);
        }
      }
    });
  }

 private:
  struct Scratch {
    std::vector<float> pos, dirs, tout, cin, rgb;
    std::vector<std::vector<float>> trunk_hidden, color_hidden;
  };
  DualHeadField* field_;
  ThreadPool* pool_;
  std::unique_ptr<FrequencyEncoding> dir_freq_;
  int enc_dim_ = 0, dir_dim_ = 0, out_dim_ = 0, color_in_ = 0;
  int64_t n_ = 0;
  std::vector<Scratch> scratch_;
  std::vector<float> enc_, dir_enc_;
};

std::unique_ptr<MultiPassEvaluator> DualHeadField::MakeMultiPassEvaluator(ThreadPool* pool) {
  return std::make_unique<DualHeadMultiPass>(this, pool);
}

}  // namespace plantnerf
