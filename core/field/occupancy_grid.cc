#include "core/field/occupancy_grid.h"

#include <algorithm>
#include <numeric>

#include "core/field/field.h"
#include "core/util/check.h"
#include "core/util/rng.h"
#include "core/util/threads.h"

namespace plantnerf {

bool OccupancyGridOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (resolution < 8 || resolution > 512) return fail("resolution must be in [8, 512]");
  if (!(decay > 0.0f && decay <= 1.0f)) return fail("decay must be in (0, 1]");
  if (!(density_threshold >= 0.0f)) return fail("density_threshold must be >= 0");
  if (warmup_updates < 0) return fail("warmup_updates must be >= 0");
  if (cells_per_update < 1) return fail("cells_per_update must be >= 1");
  if (!(min_occupied_fraction > 0.0f && min_occupied_fraction <= 1.0f))
    return fail("min_occupied_fraction must be in (0, 1]");
  return true;
}

Json OccupancyGridOptions::ToJson() const {
  return Json{{"resolution", resolution},
              {"decay", decay},
              {"density_threshold", density_threshold},
              {"warmup_updates", warmup_updates},
              {"cells_per_update", cells_per_update},
              {"min_occupied_fraction", min_occupied_fraction}};
}

OccupancyGridOptions OccupancyGridOptions::FromJson(const Json& j, const std::string& context) {
  OccupancyGridOptions o;
  o.resolution = JsonGetOr<int>(j, "resolution", o.resolution, context, "an integer");
  o.decay = JsonGetOr<float>(j, "decay", o.decay, context, "a number");
  o.density_threshold =
      JsonGetOr<float>(j, "density_threshold", o.density_threshold, context, "a number");
  o.warmup_updates = JsonGetOr<int>(j, "warmup_updates", o.warmup_updates, context, "an integer");
  o.cells_per_update =
      JsonGetOr<int64_t>(j, "cells_per_update", o.cells_per_update, context, "an integer");
  o.min_occupied_fraction =
      JsonGetOr<float>(j, "min_occupied_fraction", o.min_occupied_fraction, context, "a number");
  std::string error;
  if (!o.IsValid(&error)) throw UserError(context, "invalid occupancy grid options: " + error);
  return o;
}

OccupancyGrid::OccupancyGrid(const OccupancyGridOptions& options) : options_(options) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("occupancy grid", error);
  const int64_t cells = int64_t(options.resolution) * options.resolution * options.resolution;
  ema_.assign(cells, 0.0f);
  bits_.assign((cells + 63) / 64, ~uint64_t{0});
  if (cells % 64) bits_.back() = (uint64_t{1} << (cells % 64)) - 1;
  num_occupied_ = cells;
}

double OccupancyGrid::OccupiedFraction() const {
  return static_cast<double>(num_occupied_) / static_cast<double>(ema_.size());
}

void OccupancyGrid::RebuildBits(bool threshold_now) {
  const int64_t cells = static_cast<int64_t>(ema_.size());
  std::fill(bits_.begin(), bits_.end(), 0);
  if (!threshold_now && num_updates_ <= options_.warmup_updates) {
    // Warm-up: everything stays occupied.
    for (int64_t c = 0; c < cells; ++c) bits_[c >> 6] |= uint64_t{1} << (c & 63);
    num_occupied_ = cells;
    return;
  }
  double sum = 0.0;
  for (float v : ema_) sum += v;
  const float mean = static_cast<float>(sum / cells);
  const float threshold = std::min(options_.density_threshold, mean);
  int64_t count = 0;
  for (int64_t c = 0; c < cells; ++c) {
    if (ema_[c] > threshold) {
      bits_[c >> 6] |= uint64_t{1} << (c & 63);
      ++count;
    }
  }
  const int64_t min_count =
      std::max<int64_t>(1, static_cast<int64_t>(options_.min_occupied_fraction * cells));
  if (count < min_count) {
    // Never let the grid empty: keep the min_count cells with the largest EMA (ties by index).
    std::vector<uint32_t> order(cells);
    std::iota(order.begin(), order.end(), 0u);
    std::nth_element(order.begin(), order.begin() + (min_count - 1), order.end(),
                     [&](uint32_t a, uint32_t b) {
                       return ema_[a] != ema_[b] ? ema_[a] > ema_[b] : a < b;
                     });
    for (int64_t i = 0; i < min_count; ++i)
      bits_[order[i] >> 6] |= uint64_t{1} << (order[i] & 63);
    count = 0;
    for (uint64_t w : bits_) count += __builtin_popcountll(w);
  }
  num_occupied_ = count;
}

namespace {

// The cells grouped by 8×8×8 block of the grid (a stable counting sort; blocks in x-fastest
// order): the density queries of one block then share the hash-grid entries of the coarse and
// middle levels in cache, where random order would miss at nearly every level.
std::vector<uint32_t> SortByBlock(const std::vector<uint32_t>& cells, int r) {
  const int nb = (r + 7) / 8;
  auto block = [&](uint32_t c) {
    const uint32_t ix = c % r, iy = (c / r) % r, iz = c / (uint32_t(r) * r);
    return (ix / 8) + nb * ((iy / 8) + nb * (iz / 8));
  };
  std::vector<uint32_t> start(size_t(nb) * nb * nb + 1, 0);
  for (uint32_t c : cells) ++start[block(c) + 1];
  for (size_t b = 1; b < start.size(); ++b) start[b] += start[b - 1];
  std::vector<uint32_t> sorted(cells.size());
  for (uint32_t c : cells) sorted[start[block(c)]++] = c;
  return sorted;
}

}  // namespace

void OccupancyGrid::Update(const Field& field, uint64_t seed, ThreadPool* pool) {
  const int r = options_.resolution;
  const int64_t cells = static_cast<int64_t>(ema_.size());
  Rng rng(seed, 11);
  std::vector<uint32_t> chosen;
  if (num_updates_ < options_.warmup_updates || options_.cells_per_update >= cells) {
    chosen.resize(cells);
    std::iota(chosen.begin(), chosen.end(), 0u);
  } else {
    const int64_t k = options_.cells_per_update;
    chosen.reserve(2 * k);
    for (int64_t i = 0; i < k; ++i) chosen.push_back(rng.UniformInt(static_cast<uint32_t>(cells)));
    // Plus random occupied cells (instant-ngp), so occupied regions are refreshed often.
    std::vector<uint32_t> occupied;
    occupied.reserve(num_occupied_);
    for (size_t w = 0; w < bits_.size(); ++w)
      for (uint64_t word = bits_[w]; word; word &= word - 1)
        occupied.push_back(static_cast<uint32_t>(w * 64 + __builtin_ctzll(word)));
    if (!occupied.empty())
      for (int64_t i = 0; i < k; ++i)
        chosen.push_back(occupied[rng.UniformInt(static_cast<uint32_t>(occupied.size()))]);
  }
  chosen = SortByBlock(chosen, r);
  const int64_t m = static_cast<int64_t>(chosen.size());
  std::vector<float> points(3 * m), sigma(m);
  for (int64_t i = 0; i < m; ++i) {
    const uint32_t c = chosen[i];
    const int ix = c % r, iy = (c / r) % r, iz = c / (uint32_t(r) * r);
    points[3 * i] = (ix + rng.Uniform()) / r;
    points[3 * i + 1] = (iy + rng.Uniform()) / r;
    points[3 * i + 2] = (iz + rng.Uniform()) / r;
  }
  (void)pool;  // the field parallelises DensityOnly with its own pool
  field.DensityOnly(points.data(), m, sigma.data());
  // Decay every cell, then take the max with the new samples (a cell chosen twice keeps the max).
  for (float& v : ema_) v *= options_.decay;
  for (int64_t i = 0; i < m; ++i) {
    const float s = sigma[i] == sigma[i] ? sigma[i] : 0.0f;  // NaN never marks a cell
    float& e = ema_[chosen[i]];
    e = std::max(e, s);
  }
  ++num_updates_;
  RebuildBits(/*threshold_now=*/false);
}

void OccupancyGrid::SetDensityEma(const std::vector<float>& ema) {
  THROW_CHECK_EQ(ema.size(), ema_.size());
  ema_ = ema;
  RebuildBits(/*threshold_now=*/true);
}

OccupancyGrid::State OccupancyGrid::GetState() const { return State{ema_, bits_, num_updates_}; }

void OccupancyGrid::SetState(const State& state) {
  THROW_CHECK_EQ(state.ema.size(), ema_.size());
  THROW_CHECK_EQ(state.bits.size(), bits_.size());
  ema_ = state.ema;
  bits_ = state.bits;
  num_updates_ = state.num_updates;
  num_occupied_ = 0;
  for (uint64_t w : bits_) num_occupied_ += __builtin_popcountll(w);
}

}  // namespace plantnerf
