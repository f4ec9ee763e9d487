#include "core/field/encoding.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <numbers>

#include "core/field/huge_pages.h"
#include "core/field/spherical_harmonics.h"
#include "core/util/check.h"
#include "core/util/rng.h"
#include "core/util/threads.h"

namespace plantnerf {

// ---- Frequency encoding --------------------------------------------------------------------

FrequencyEncoding::FrequencyEncoding(int input_dim, int num_bands, bool include_input)
    : input_dim_(input_dim),
      num_bands_(num_bands),
      include_input_(include_input),
      output_dim_((include_input ? input_dim : 0) + 2 * input_dim * num_bands),
      band_weights_(num_bands, 1.0f) {
  THROW_CHECK_GT(input_dim, 0);
  THROW_CHECK_GE(num_bands, 0);
}

void FrequencyEncoding::SetAnnealing(float progress, int min_bands) {
  progress = std::clamp(progress, 0.0f, 1.0f);
  const float reach = min_bands + progress * (num_bands_ - min_bands);
  for (int k = 0; k < num_bands_; ++k) band_weights_[k] = std::clamp(reach - k, 0.0f, 1.0f);
}

void FrequencyEncoding::Forward(const float* x, int64_t m, float* out) const {
  const int d = input_dim_;
  for (int64_t s = 0; s < m; ++s) {
    const float* xs = x + s * d;
    float* o = out + s * output_dim_;
    if (include_input_) {
      for (int i = 0; i < d; ++i) o[i] = xs[i];
      o += d;
    }
    for (int k = 0; k < num_bands_; ++k) {
      const float freq = std::ldexp(std::numbers::pi_v<float>, k);
      const float wk = band_weights_[k];
      for (int i = 0; i < d; ++i) {
        const float a = freq * xs[i];
        o[i] = wk * std::sin(a);
        o[d + i] = wk * std::cos(a);
      }
      o += 2 * d;
    }
  }
}

void FrequencyEncoding::Backward(const float* x, const float* d_out, int64_t m,
                                 float* d_x) const {
  const int d = input_dim_;
  for (int64_t s = 0; s < m; ++s) {
    const float* xs = x + s * d;
    const float* g = d_out + s * output_dim_;
    float* dx = d_x + s * d;
    for (int i = 0; i < d; ++i) dx[i] = 0.0f;
    if (include_input_) {
      for (int i = 0; i < d; ++i) dx[i] += g[i];
      g += d;
    }
    for (int k = 0; k < num_bands_; ++k) {
      const float freq = std::ldexp(std::numbers::pi_v<float>, k);
      const float wk = band_weights_[k];
      for (int i = 0; i < d; ++i) {
        const float a = freq * xs[i];
        dx[i] += wk * freq * (g[i] * std::cos(a) - g[d + i] * std::sin(a));
      }
      g += 2 * d;
    }
  }
}

// ---- Hash grid -----------------------------------------------------------------------------

bool HashGridOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (num_levels < 1 || num_levels > 32) return fail("num_levels must be in [1, 32]");
  if (features_per_level != 1 && features_per_level != 2 && features_per_level != 4 &&
      features_per_level != 8)
    return fail("features_per_level must be 1, 2, 4 or 8");
  if (log2_table_size < 10 || log2_table_size > 24)
    return fail("log2_table_size must be in [10, 24]");
  if (base_resolution < 2) return fail("base_resolution must be >= 2");
  if (max_resolution < base_resolution || max_resolution > (1 << 15))
    return fail("max_resolution must be in [base_resolution, 32768]");
  if (!(init_scale >= 0.0f && init_scale < 1.0f)) return fail("init_scale must be in [0, 1)");
  return true;
}

Json HashGridOptions::ToJson() const {
  return Json{{"n_levels", num_levels},
              {"n_features_per_level", features_per_level},
              {"log2_hashmap_size", log2_table_size},
              {"base_resolution", base_resolution},
              {"max_resolution", max_resolution},
              {"init_scale", init_scale}};
}

HashGridOptions HashGridOptions::FromJson(const Json& j, const std::string& context) {
  HashGridOptions o;
  o.num_levels = JsonGetOr<int>(j, "n_levels", o.num_levels, context, "an integer");
  o.features_per_level =
      JsonGetOr<int>(j, "n_features_per_level", o.features_per_level, context, "an integer");
  o.log2_table_size =
      JsonGetOr<int>(j, "log2_hashmap_size", o.log2_table_size, context, "an integer");
  o.base_resolution = JsonGetOr<int>(j, "base_resolution", o.base_resolution, context, "an integer");
  o.max_resolution = JsonGetOr<int>(j, "max_resolution", o.max_resolution, context, "an integer");
  o.init_scale = JsonGetOr<float>(j, "init_scale", o.init_scale, context, "a number");
  std::string error;
  if (!o.IsValid(&error)) throw UserError(context, "invalid hash grid options: " + error);
  return o;
}

HashGridEncoding::HashGridEncoding(const HashGridOptions& options, uint64_t seed)
    : options_(options) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("hash grid", error);
  const int L = options.num_levels;
  const double b = L > 1 ? std::exp((std::log(double(options.max_resolution)) -
                                     std::log(double(options.base_resolution))) /
                                    (L - 1))
                         : 1.0;
  const uint64_t T = uint64_t{1} << options.log2_table_size;
  uint64_t offset = 0;
  for (int l = 0; l < L; ++l) {
    const int res = static_cast<int>(std::floor(options.base_resolution * std::pow(b, l) + 1e-6));
    const uint64_t verts = uint64_t(res + 1) * (res + 1) * (res + 1);
    const bool dense = verts <= T;
    const uint64_t size = dense ? verts : T;
    level_resolution_.push_back(res);
    level_dense_.push_back(dense);
    level_offset_.push_back(static_cast<uint32_t>(offset));
    level_size_.push_back(static_cast<uint32_t>(size));
    offset += (size + 63) / 64 * 64;  // 64-row aligned: touched-bit words never straddle levels
  }
  level_weights_.assign(L, 1.0f);
  const int F = options.features_per_level;
  table_.name = "hash_grid.table";
  table_.sparse = true;
  table_.row_size = F;
  AssignHugePages(&table_.values, offset * F);
  AssignHugePages(&table_.grads, offset * F);
  Rng rng(seed, 17);
  for (float& v : table_.values) v = (2.0f * rng.Uniform() - 1.0f) * options.init_scale;
  touched_bits_.assign(offset / 64, 0);
}

void HashGridEncoding::SetAnnealing(float progress, int min_levels) {
  progress = std::clamp(progress, 0.0f, 1.0f);
  const int L = options_.num_levels;
  const float reach = min_levels + progress * (L - min_levels);
  for (int l = 0; l < L; ++l) level_weights_[l] = std::clamp(reach - l, 0.0f, 1.0f);
}

namespace {

// Corner indices (rows relative to the level) and trilinear weights of one sample at one level.
struct Corners {
  uint32_t index[8];
  float weight[8];
  float frac[3];
  int cell[3];
};

inline float ClampUnit(float v) {
  // NaN → 0 so a bad input never indexes outside the table.
  return v >= 0.0f ? (v <= 1.0f ? v : 1.0f) : 0.0f;
}

inline void ComputeCorners(const float* x, int res, bool dense, uint32_t size, Corners* c) {
  for (int a = 0; a < 3; ++a) {
    const float p = ClampUnit(x[a]) * res;
    int i = static_cast<int>(p);
    if (i >= res) i = res - 1;
    c->cell[a] = i;
    c->frac[a] = p - i;
  }
  const uint32_t stride = res + 1;
  for (int corner = 0; corner < 8; ++corner) {
    const uint32_t ix = c->cell[0] + (corner & 1);
    const uint32_t iy = c->cell[1] + ((corner >> 1) & 1);
    const uint32_t iz = c->cell[2] + ((corner >> 2) & 1);
    c->index[corner] = dense ? ix + stride * (iy + stride * iz)
                             : (ix ^ (iy * 2654435761u) ^ (iz * 805459861u)) & (size - 1);
    const float wx = (corner & 1) ? c->frac[0] : 1.0f - c->frac[0];
    const float wy = ((corner >> 1) & 1) ? c->frac[1] : 1.0f - c->frac[1];
    const float wz = ((corner >> 2) & 1) ? c->frac[2] : 1.0f - c->frac[2];
    c->weight[corner] = wx * wy * wz;
  }
}

// Corners of kBlock samples at once in lane-major arrays, so the compiler vectorises the index
// and weight arithmetic across samples (the per-sample version is ~100 scalar ops per level).
constexpr int kBlock = 16;
struct CornerBlock {
  uint32_t index[8][kBlock];
  float weight[8][kBlock];
  uint64_t cell[kBlock];  // the cell's integer coordinates packed (x | y << 16 | z << 32)
};

template <bool kDense>
inline void ComputeCornerBlock(const float* x, int count, int res, uint32_t size,
                               CornerBlock* cb) {
  float f[3][kBlock];
  uint32_t c[3][kBlock];
  for (int a = 0; a < 3; ++a) {
    for (int j = 0; j < kBlock; ++j) {
      const float v = j < count ? x[3 * j + a] : 0.0f;
      const float p = ClampUnit(v) * res;
      int i = static_cast<int>(p);
      i = i < res ? i : res - 1;
      c[a][j] = static_cast<uint32_t>(i);
      f[a][j] = p - i;
    }
  }
  for (int j = 0; j < kBlock; ++j)
    cb->cell[j] = c[0][j] | (uint64_t{c[1][j]} << 16) | (uint64_t{c[2][j]} << 32);
  const uint32_t stride = res + 1;
  for (int corner = 0; corner < 8; ++corner) {
    const uint32_t ox = corner & 1, oy = (corner >> 1) & 1, oz = (corner >> 2) & 1;
    for (int j = 0; j < kBlock; ++j) {
      const uint32_t ix = c[0][j] + ox, iy = c[1][j] + oy, iz = c[2][j] + oz;
      cb->index[corner][j] = kDense ? ix + stride * (iy + stride * iz)
                                    : (ix ^ (iy * 2654435761u) ^ (iz * 805459861u)) & (size - 1);
      const float wx = ox ? f[0][j] : 1.0f - f[0][j];
      const float wy = oy ? f[1][j] : 1.0f - f[1][j];
      const float wz = oz ? f[2][j] : 1.0f - f[2][j];
      cb->weight[corner][j] = wx * wy * wz;
    }
  }
}

inline void ComputeCornerBlock(const float* x, int count, int res, bool dense, uint32_t size,
                               CornerBlock* cb) {
  if (dense) {
    ComputeCornerBlock<true>(x, count, res, size, cb);
  } else {
    ComputeCornerBlock<false>(x, count, res, size, cb);
  }
}

// Adds one gradient row: on the first touch since ZeroGrad (its bit clear) the row's old,
// stale content is dropped instead of added to (branch-free), and the bit is set.
template <int F>
inline void AddToRow(float* e, uint32_t row, const float* add, uint64_t* bits) {
  uint64_t& word = bits[row >> 6];
  const uint64_t bit = uint64_t{1} << (row & 63);
  const uint32_t keep = 0u - static_cast<uint32_t>((word & bit) != 0);  // all ones if touched
  word |= bit;
  for (int f = 0; f < F; ++f)
    e[f] = std::bit_cast<float>(std::bit_cast<uint32_t>(e[f]) & keep) + add[f];
}

// The table gradient of one level: for each sample s (gradient g + s·g_stride, F floats) adds
// lw·weight_k·g to the 8 corner rows. Consecutive samples in the same cell (most samples of a
// ray at the coarse levels) are summed in registers first and written once per run of samples,
// so the coarse levels do not serialise on store-to-load forwarding of the same rows.
template <int F>
void ScatterLevel(const float* x, const float* g, int64_t g_stride, int64_t n, int res,
                  bool dense, uint32_t size, uint32_t offset, float lw, float* gl,
                  uint64_t* bits) {
  CornerBlock blocks[2];
  const int64_t n_blocks = (n + kBlock - 1) / kBlock;
  auto prepare = [&](int64_t b, CornerBlock* cb) {
    const int64_t s0 = b * kBlock;
    const int count = static_cast<int>(std::min<int64_t>(kBlock, n - s0));
    ComputeCornerBlock(x + 3 * s0, count, res, dense, size, cb);
    for (int j = 0; j < count; ++j) {
      if (j > 0 && cb->cell[j] == cb->cell[j - 1]) continue;
      for (int k = 0; k < 8; k += 2)  // x-neighbours mostly share a cache line
        __builtin_prefetch(gl + static_cast<size_t>(F) * cb->index[k][j], 1, 3);
    }
  };
  constexpr uint64_t kNoRun = ~uint64_t{0};
  uint64_t run_cell = kNoRun;
  uint32_t run_index[8] = {};
  float acc[8][F];
  auto flush = [&] {
    for (int k = 0; k < 8; ++k)
      AddToRow<F>(gl + static_cast<size_t>(F) * run_index[k], offset + run_index[k], acc[k], bits);
  };
  prepare(0, &blocks[0]);
  for (int64_t b = 0; b < n_blocks; ++b) {
    if (b + 1 < n_blocks) prepare(b + 1, &blocks[(b + 1) & 1]);
    const CornerBlock& cb = blocks[b & 1];
    const int64_t s0 = b * kBlock;
    const int count = static_cast<int>(std::min<int64_t>(kBlock, n - s0));
    for (int j = 0; j < count; ++j) {
      const float* gs = g + (s0 + j) * g_stride;
      bool any = false;
      for (int f = 0; f < F; ++f) any |= (gs[f] != 0.0f);
      if (!any) continue;  // dropped, or a zero-weight level
      if (cb.cell[j] != run_cell) {
        if (run_cell != kNoRun) flush();
        run_cell = cb.cell[j];
        for (int k = 0; k < 8; ++k) {
          run_index[k] = cb.index[k][j];
          for (int f = 0; f < F; ++f) acc[k][f] = 0.0f;
        }
      }
      for (int k = 0; k < 8; ++k) {
        const float w = lw * cb.weight[k][j];
        for (int f = 0; f < F; ++f) acc[k][f] += w * gs[f];
      }
    }
  }
  if (run_cell != kNoRun) flush();
}

}  // namespace


void HashGridEncoding::Forward(const float* x, int64_t m, float* out) const {
  const int L = options_.num_levels;
  const int F = options_.features_per_level;
  const int D = L * F;
  const float* table = table_.values.data();
  // Level-major: one level's table stays hot in cache while every sample of the chunk reads it.
  // Blocks of kBlock samples: corners of block b+1 are computed (vectorised) and their lines
  // prefetched before the gathers of block b.
  CornerBlock blocks[2];
  const int64_t n_blocks = (m + kBlock - 1) / kBlock;
  for (int l = 0; l < L; ++l) {
    const float lw = level_weights_[l];
    const int res = level_resolution_[l];
    const bool dense = level_dense_[l];
    const uint32_t size = level_size_[l];
    const float* tl = table + static_cast<size_t>(level_offset_[l]) * F;
    if (lw == 0.0f) {
      for (int64_t s = 0; s < m; ++s)
        for (int f = 0; f < F; ++f) out[s * D + l * F + f] = 0.0f;
      continue;
    }
    auto prepare = [&](int64_t b, CornerBlock* cb) {
      const int64_t s0 = b * kBlock;
      const int count = static_cast<int>(std::min<int64_t>(kBlock, m - s0));
      ComputeCornerBlock(x + 3 * s0, count, res, dense, size, cb);
      for (int k = 0; k < 8; k += 2)  // x-neighbours mostly share a cache line
        for (int j = 0; j < count; ++j)
          __builtin_prefetch(tl + static_cast<size_t>(F) * cb->index[k][j], 0, 3);
    };
    prepare(0, &blocks[0]);
    for (int64_t b = 0; b < n_blocks; ++b) {
      if (b + 1 < n_blocks) prepare(b + 1, &blocks[(b + 1) & 1]);
      const CornerBlock& cb = blocks[b & 1];
      const int64_t s0 = b * kBlock;
      const int count = static_cast<int>(std::min<int64_t>(kBlock, m - s0));
      for (int j = 0; j < count; ++j) {
        float* ol = out + (s0 + j) * D + l * F;
        if (F == 2) {
          float a0 = 0, a1 = 0;
          for (int k = 0; k < 8; ++k) {
            const float* e = tl + 2 * cb.index[k][j];
            a0 += cb.weight[k][j] * e[0];
            a1 += cb.weight[k][j] * e[1];
          }
          ol[0] = lw * a0;
          ol[1] = lw * a1;
        } else {
          for (int f = 0; f < F; ++f) ol[f] = 0.0f;
          for (int k = 0; k < 8; ++k) {
            const float* e = tl + static_cast<size_t>(F) * cb.index[k][j];
            for (int f = 0; f < F; ++f) ol[f] += cb.weight[k][j] * e[f];
          }
          for (int f = 0; f < F; ++f) ol[f] *= lw;
        }
      }
    }
  }
}

void HashGridEncoding::BackwardTable(const float* x, const float* d_out, int64_t n,
                                     ThreadPool* pool, GradLayout layout) {
  const int L = options_.num_levels;
  const int F = options_.features_per_level;
  const bool level_major = layout == GradLayout::kLevelMajor;
  const int64_t stride = level_major ? F : int64_t{L} * F;  // floats between two samples
  float* grads = table_.grads.data();
  auto run_level = [&](int l) {
    const float lw = level_weights_[l];
    if (lw == 0.0f) return;
    const int res = level_resolution_[l];
    const bool dense = level_dense_[l];
    const uint32_t size = level_size_[l];
    const uint32_t offset = level_offset_[l];
    float* gl = grads + static_cast<size_t>(offset) * F;
    uint64_t* bits = touched_bits_.data();
    const float* g = d_out + (level_major ? l * n * F : int64_t{l} * F);
    switch (F) {
      case 1: ScatterLevel<1>(x, g, stride, n, res, dense, size, offset, lw, gl, bits); break;
      case 2: ScatterLevel<2>(x, g, stride, n, res, dense, size, offset, lw, gl, bits); break;
      case 4: ScatterLevel<4>(x, g, stride, n, res, dense, size, offset, lw, gl, bits); break;
      default: ScatterLevel<8>(x, g, stride, n, res, dense, size, offset, lw, gl, bits); break;
    }
  };
  if (pool == nullptr || pool->num_threads() == 1) {
    for (int l = 0; l < L; ++l) run_level(l);
  } else {
    // Levels by decreasing cost (hashed before dense, larger first), each taken by the next free
    // thread: the threads finish together, and every level's sum is the same whoever runs it.
    std::vector<int> order(L);
    for (int l = 0; l < L; ++l) order[l] = l;
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
      if (level_dense_[a] != level_dense_[b]) return !level_dense_[a];
      return level_size_[a] > level_size_[b] || (level_size_[a] == level_size_[b] &&
                                                 level_resolution_[a] > level_resolution_[b]);
    });
    std::atomic<int> next{0};
    const int T = pool->num_threads();
    pool->ParallelFor(0, T, [&](int64_t, int64_t, int) {
      for (int k = next++; k < L; k = next++) run_level(order[k]);
    });
  }
  // Touched rows, sorted and unique, from the bitmap (sequential access for the optimiser). With
  // a pool: count per word range, then each thread fills its own slice (same order, same list).
  const int64_t n_words = static_cast<int64_t>(touched_bits_.size());
  const int T = pool ? pool->num_threads() : 1;
  if (T == 1 || n_words < 4096) {
    table_.touched_rows.clear();
    for (int64_t w = 0; w < n_words; ++w) {
      uint64_t word = touched_bits_[w];
      while (word) {
        table_.touched_rows.push_back(static_cast<uint32_t>(w * 64 + __builtin_ctzll(word)));
        word &= word - 1;
      }
    }
    return;
  }
  std::vector<int64_t> range_begin(T + 1), count(T, 0);
  for (int t = 0; t <= T; ++t) range_begin[t] = n_words * t / T;
  pool->ParallelFor(0, T, [&](int64_t b, int64_t e, int) {
    for (int64_t t = b; t < e; ++t) {
      int64_t c = 0;
      for (int64_t w = range_begin[t]; w < range_begin[t + 1]; ++w)
        c += __builtin_popcountll(touched_bits_[w]);
      count[t] = c;
    }
  });
  std::vector<int64_t> start(T + 1, 0);
  for (int t = 0; t < T; ++t) start[t + 1] = start[t] + count[t];
  table_.touched_rows.resize(static_cast<size_t>(start[T]));
  uint32_t* rows = table_.touched_rows.data();
  pool->ParallelFor(0, T, [&](int64_t b, int64_t e, int) {
    for (int64_t t = b; t < e; ++t) {
      uint32_t* out = rows + start[t];
      for (int64_t w = range_begin[t]; w < range_begin[t + 1]; ++w) {
        uint64_t word = touched_bits_[w];
        while (word) {
          *out++ = static_cast<uint32_t>(w * 64 + __builtin_ctzll(word));
          word &= word - 1;
        }
      }
    }
  });
}

void HashGridEncoding::BackwardPositions(const float* x, const float* d_out, int64_t m,
                                         float* d_x) const {
  const int L = options_.num_levels;
  const int F = options_.features_per_level;
  const int D = L * F;
  const float* table = table_.values.data();
  Corners c;
  for (int64_t s = 0; s < m; ++s) {
    const float* xs = x + 3 * s;
    float* dx = d_x + 3 * s;
    dx[0] = dx[1] = dx[2] = 0.0f;
    for (int l = 0; l < L; ++l) {
      const float lw = level_weights_[l];
      if (lw == 0.0f) continue;
      const int res = level_resolution_[l];
      ComputeCorners(xs, res, level_dense_[l], level_size_[l], &c);
      const float* tl = table + static_cast<size_t>(level_offset_[l]) * F;
      const float* g = d_out + s * D + l * F;
      for (int k = 0; k < 8; ++k) {
        const float* e = tl + static_cast<size_t>(F) * c.index[k];
        float ge = 0.0f;
        for (int f = 0; f < F; ++f) ge += g[f] * e[f];
        ge *= lw;
        // d weight / d frac_a for this corner, times d frac / d x = res.
        for (int a = 0; a < 3; ++a) {
          float dw = ((k >> a) & 1) ? 1.0f : -1.0f;
          for (int b = 0; b < 3; ++b) {
            if (b == a) continue;
            dw *= ((k >> b) & 1) ? c.frac[b] : 1.0f - c.frac[b];
          }
          dx[a] += ge * dw * res;
        }
      }
    }
    for (int a = 0; a < 3; ++a)
      if (!(xs[a] > 0.0f && xs[a] < 1.0f)) dx[a] = 0.0f;
  }
}

void HashGridEncoding::ZeroGrad() { ZeroGrad(nullptr); }

void HashGridEncoding::ZeroGrad(ThreadPool* pool) {
  // Only the touched bits are cleared: the next BackwardTable overwrites a row's gradient on its
  // first touch, so the gradient buffer itself is never swept (it is as large as the table).
  (void)pool;
  const int64_t n = static_cast<int64_t>(table_.touched_rows.size());
  if (n > static_cast<int64_t>(touched_bits_.size())) {
    std::fill(touched_bits_.begin(), touched_bits_.end(), 0);
  } else {
    for (const uint32_t row : table_.touched_rows) touched_bits_[row >> 6] = 0;
  }
  table_.touched_rows.clear();
}

// ---- Spherical harmonics -------------------------------------------------------------------

void SphericalHarmonics16(const float* directions, int64_t m, float* out) {
  for (int64_t s = 0; s < m; ++s) SphericalHarmonics16Of(directions + 3 * s, out + 16 * s);
}

}  // namespace plantnerf
