// Occupancy grid over the unit box (instant-ngp style): a dense R³ grid of density EMAs and a
// bitfield of occupied cells that ray marching uses to skip empty space.
//
// Update policy (grids can collapse, so this is conservative):
//  - warm-up: for the first `warmup_updates` updates every cell stays occupied and every cell is
//    sampled; afterwards `cells_per_update` random cells plus the same number of random occupied
//    cells are re-sampled per update;
//  - EMA: ema = max(ema · decay, σ(random point in the cell));
//  - threshold: occupied ⇔ ema > min(density_threshold, mean ema);
//  - never empty: if fewer than `min_occupied_fraction` of the cells pass, the cells with the
//    largest EMA are kept occupied up to that fraction.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/util/json.h"

namespace plantnerf {

class Field;
class ThreadPool;

// Options of the occupancy grid.
struct OccupancyGridOptions {
  int resolution = 64;             // cells per axis (8…512)
  float decay = 0.95f;             // EMA decay per update, in (0, 1]
  float density_threshold = 0.01f;  // σ (unit-box units) above which a cell is occupied
  int warmup_updates = 16;         // updates during which all cells stay occupied and are sampled
  int64_t cells_per_update = 1 << 16;  // random cells re-sampled per update after warm-up
  float min_occupied_fraction = 0.01f;  // never fewer occupied cells than this fraction (> 0)
  // Validates the options; writes what is wrong to `error`.
  bool IsValid(std::string* error) const;
  // JSON round trip (missing keys keep defaults; bad values throw UserError).
  Json ToJson() const;
  // Parses options from JSON; `context` names where it came from.
  static OccupancyGridOptions FromJson(const Json& j, const std::string& context);
};

// The grid. All cells start occupied (a fresh grid never skips anything).
class OccupancyGrid {
 public:
  // Builds a grid; throws UserError when the options are invalid.
  explicit OccupancyGrid(const OccupancyGridOptions& options = {});

  // The options it was built with.
  const OccupancyGridOptions& options() const { return options_; }
  // Cells per axis.
  int resolution() const { return options_.resolution; }

  // True when the cell containing unit-box point (x, y, z) is occupied; false outside [0,1)^3.
  bool IsOccupied(float x, float y, float z) const {
    if (!(x >= 0.f && x < 1.f && y >= 0.f && y < 1.f && z >= 0.f && z < 1.f)) return false;
    const int r = options_.resolution;
    const uint32_t idx = CellIndex(static_cast<int>(x * r), static_cast<int>(y * r),
                                   static_cast<int>(z * r));
    return (bits_[idx >> 6] >> (idx & 63)) & 1ull;
  }
  // True when cell (i, j, k) is occupied.
  bool IsCellOccupied(int i, int j, int k) const {
    const uint32_t idx = CellIndex(i, j, k);
    return (bits_[idx >> 6] >> (idx & 63)) & 1ull;
  }
  // Linear index of cell (i, j, k): i + r·(j + r·k).
  uint32_t CellIndex(int i, int j, int k) const {
    const uint32_t r = options_.resolution;
    return static_cast<uint32_t>(i) + r * (static_cast<uint32_t>(j) + r * static_cast<uint32_t>(k));
  }

  // One update from the field's density (see the policy above). Deterministic for a fixed seed
  // and thread count. `pool` may be null.
  void Update(const Field& field, uint64_t seed, ThreadPool* pool = nullptr);

  // Sets the EMA of every cell (tests, loading; ema.size() == r³) and thresholds it at once
  // (no warm-up), keeping the never-empty rule.
  void SetDensityEma(const std::vector<float>& ema);

  // Number of occupied cells.
  int64_t NumOccupied() const { return num_occupied_; }
  // Fraction of occupied cells.
  double OccupiedFraction() const;
  // Number of Update() calls so far.
  int64_t NumUpdates() const { return num_updates_; }
  // Per-cell density EMA (r³).
  const std::vector<float>& density_ema() const { return ema_; }
  // Occupancy bits (r³ bits in 64-bit words).
  const std::vector<uint64_t>& bits() const { return bits_; }

  // Full state (for checkpoints that resume bit-exactly).
  struct State {
    std::vector<float> ema;
    std::vector<uint64_t> bits;
    int64_t num_updates = 0;
  };
  // Returns the full state.
  State GetState() const;
  // Restores a state returned by GetState() (sizes must match the resolution).
  void SetState(const State& state);

 private:
  void RebuildBits(bool threshold_now);

  OccupancyGridOptions options_;
  std::vector<float> ema_;
  std::vector<uint64_t> bits_;
  int64_t num_occupied_ = 0;
  int64_t num_updates_ = 0;
};

}  // namespace plantnerf
