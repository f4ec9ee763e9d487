#include "core/guidance/plant_region.h"

#include <algorithm>
#include <cstdint>
#include <vector>

namespace plantnerf::guidance {

OccupancyGrid PlantOnlyGrid(const OccupancyGrid& grid, int dilation) {
  const int r = grid.resolution();
  const int64_t n = static_cast<int64_t>(r) * r * r;
  auto index = [r](int i, int j, int k) { return i + static_cast<int64_t>(r) * (j + static_cast<int64_t>(r) * k); };
  std::vector<int32_t> label(n, -1);
  std::vector<int64_t> stack;
  int best = -1;
  int64_t best_size = 0;
  int next = 0;
  for (int k = 0; k < r; ++k)
    for (int j = 0; j < r; ++j)
      for (int i = 0; i < r; ++i) {
        if (!grid.IsCellOccupied(i, j, k) || label[index(i, j, k)] >= 0) continue;
        const int id = next++;
        int64_t size = 0;
        stack.assign(1, index(i, j, k));
        label[index(i, j, k)] = id;
        while (!stack.empty()) {
          const int64_t c = stack.back();
          stack.pop_back();
          ++size;
          const int ci = static_cast<int>(c % r), cj = static_cast<int>((c / r) % r), ck = static_cast<int>(c / (static_cast<int64_t>(r) * r));
          for (int dk = -1; dk <= 1; ++dk)
            for (int dj = -1; dj <= 1; ++dj)
              for (int di = -1; di <= 1; ++di) {
                const int a = ci + di, b = cj + dj, e = ck + dk;
                if (a < 0 || b < 0 || e < 0 || a >= r || b >= r || e >= r) continue;
                const int64_t q = index(a, b, e);
                if (label[q] >= 0 || !grid.IsCellOccupied(a, b, e)) continue;
                label[q] = id;
                stack.push_back(q);
              }
        }
        if (size > best_size) {
          best_size = size;
          best = id;
        }
      }
  OccupancyGrid out = grid;
  if (best < 0) return out;
  OccupancyGrid::State state = grid.GetState();
  std::fill(state.bits.begin(), state.bits.end(), 0ull);
  for (int k = 0; k < r; ++k)
    for (int j = 0; j < r; ++j)
      for (int i = 0; i < r; ++i) {
        if (label[index(i, j, k)] != best) continue;
        for (int dk = -dilation; dk <= dilation; ++dk)
          for (int dj = -dilation; dj <= dilation; ++dj)
            for (int di = -dilation; di <= dilation; ++di) {
              const int a = i + di, b = j + dj, e = k + dk;
              if (a < 0 || b < 0 || e < 0 || a >= r || b >= r || e >= r) continue;
              const uint64_t q = static_cast<uint64_t>(index(a, b, e));
              state.bits[q >> 6] |= 1ull << (q & 63);
            }
      }
  out.SetState(state);
  return out;
}

}  // namespace plantnerf::guidance
