// Input encodings of the field: frequency (positional) encoding, the multiresolution hash grid
// (instant-ngp, Müller et al. 2022) and real spherical harmonics for directions.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/field/field.h"
#include "core/util/json.h"

namespace plantnerf {

class ThreadPool;

// γ(x) = [x, sin(2^0 π x), cos(2^0 π x), …, sin(2^{L-1} π x), cos(2^{L-1} π x)] per input
// dimension (NeRF Eq. 4). Layout per sample: the d inputs, then for each band k the d sines and
// the d cosines. Band k is multiplied by an annealing weight in [0,1] (FreeNeRF).
class FrequencyEncoding {
 public:
  // `input_dim` inputs, `num_bands` = L bands; `include_input` keeps x itself.
  FrequencyEncoding(int input_dim, int num_bands, bool include_input = true);

  // Floats per sample in the output.
  int OutputDim() const { return output_dim_; }
  // Number of bands L.
  int NumBands() const { return num_bands_; }

  // FreeNeRF mask: band k gets weight clamp(progress·L − k + min_bands, 0, 1)… precisely
  // clamp(min_bands + progress·(L − min_bands) − k, 0, 1), so `min_bands` bands are always on.
  void SetAnnealing(float progress, int min_bands);
  // The current weight of band k.
  float BandWeight(int k) const { return band_weights_[k]; }

  // out (m × OutputDim) = γ(x) for x (m × input_dim).
  void Forward(const float* x, int64_t m, float* out) const;
  // d_x (m × input_dim) = dL/dx from d_out (m × OutputDim) (overwrites d_x).
  void Backward(const float* x, const float* d_out, int64_t m, float* d_x) const;

 private:
  int input_dim_;
  int num_bands_;
  bool include_input_;
  int output_dim_;
  std::vector<float> band_weights_;
};

// Options of the hash grid encoding.
struct HashGridOptions {
  int num_levels = 16;          // L
  int features_per_level = 2;   // F (1, 2, 4 or 8)
  int log2_table_size = 19;     // T = 2^log2_table_size entries per level (hashed levels)
  int base_resolution = 16;     // N_min: cells per axis of the coarsest level
  int max_resolution = 2048;    // N_max: cells per axis of the finest level
  float init_scale = 1e-4f;     // table entries start uniform in [-init_scale, init_scale]
  // Validates the options; writes what is wrong to `error`.
  bool IsValid(std::string* error) const;
  // JSON round trip.
  Json ToJson() const;
  // Parses options (missing keys keep defaults); `context` names the source for errors.
  static HashGridOptions FromJson(const Json& j, const std::string& context);
};

// Multiresolution hash encoding. Level l has N_l = floor(N_min · b^l) cells per axis (b from
// N_min, N_max, L), (N_l+1)^3 vertices indexed densely when they fit in T entries, else by the
// spatial hash (x·1 ⊕ y·2654435761 ⊕ z·805459861) mod T. Features are trilinearly interpolated;
// output per sample: L·F floats, level-major. Table entries are float, F contiguous per entry.
class HashGridEncoding {
 public:
  // Builds the table (uniform init from `seed`). Throws UserError on invalid options.
  HashGridEncoding(const HashGridOptions& options, uint64_t seed);

  // The options.
  const HashGridOptions& options() const { return options_; }
  // Floats per sample in the output: L·F.
  int OutputDim() const { return options_.num_levels * options_.features_per_level; }
  // Cells per axis of level l.
  int LevelResolution(int l) const { return level_resolution_[l]; }
  // True when level l is indexed densely (no hashing).
  bool LevelIsDense(int l) const { return level_dense_[l]; }
  // First table row of level l.
  uint32_t LevelOffset(int l) const { return level_offset_[l]; }
  // The parameter block: the table (rows of F floats, sparse).
  ParameterBlock* table() { return &table_; }
  // Read-only table.
  const ParameterBlock& table() const { return table_; }

  // FreeNeRF-style annealing over levels: weight of level l =
  // clamp(min_levels + progress·(L − min_levels) − l, 0, 1).
  void SetAnnealing(float progress, int min_levels);
  // The current weight of level l.
  float LevelWeight(int l) const { return level_weights_[l]; }

  // out (m × L·F) for unit-box positions x (m × 3; clamped to [0,1]).
  void Forward(const float* x, int64_t m, float* out) const;

  // Layout of the gradient given to BackwardTable: kSampleMajor is n × L·F (as Forward writes
  // its output); kLevelMajor is L blocks of n × F (level l of sample s at (l·n + s)·F), which
  // the backward reads as one contiguous stream per level.
  enum class GradLayout { kSampleMajor, kLevelMajor };

  // Accumulates dL/dtable from d_out (n samples, `layout`) into table().grads and sets
  // table().touched_rows to every row touched since ZeroGrad (sorted, unique). Threads take
  // whole levels, the most expensive first (each level is summed by one thread in sample order:
  // the result does not depend on the thread count). `pool` may be null.
  void BackwardTable(const float* x, const float* d_out, int64_t n, ThreadPool* pool,
                     GradLayout layout = GradLayout::kSampleMajor);

  // d_x (m × 3) = dL/dx from d_out (overwrites). Zero where x is outside (0,1) (clamped).
  void BackwardPositions(const float* x, const float* d_out, int64_t m, float* d_x) const;

  // Starts a new gradient: clears the touched list. The gradient rows are not swept; the next
  // BackwardTable overwrites each row on its first touch, so only listed rows hold gradients
  // and rows not listed hold stale values (a lazy optimiser reads only the listed rows).
  void ZeroGrad();
  // The same (`pool` is unused: clearing the list is cheap); kept for callers that pass one.
  void ZeroGrad(ThreadPool* pool);

 private:
  HashGridOptions options_;
  std::vector<int> level_resolution_;
  std::vector<uint32_t> level_offset_;
  std::vector<uint32_t> level_size_;
  std::vector<bool> level_dense_;
  std::vector<float> level_weights_;
  ParameterBlock table_;
  std::vector<uint64_t> touched_bits_;  // one bit per row, set by BackwardTable
};

// Real spherical harmonics of degree 4 (16 coefficients, bands 0–3) of unit directions
// (the basis of instant-ngp / tiny-cuda-nn). out: m × 16.
void SphericalHarmonics16(const float* directions, int64_t m, float* out);

}  // namespace plantnerf
