#include "core/guidance/plant_region.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <fmt/format.h>

#include "core/util/check.h"

namespace plantnerf::guidance {
namespace {

// 26-connected components of the occupied cells: a label per cell (−1 when empty) and the size
// of each component.
struct Components {
  std::vector<int32_t> label;
  std::vector<int64_t> size;
};

Components LabelComponents(const OccupancyGrid& grid) {
  const int r = grid.resolution();
  const int64_t n = static_cast<int64_t>(r) * r * r;
  auto index = [r](int i, int j, int k) { return i + static_cast<int64_t>(r) * (j + static_cast<int64_t>(r) * k); };
  Components c;
  c.label.assign(n, -1);
  std::vector<int64_t> stack;
  for (int k = 0; k < r; ++k)
    for (int j = 0; j < r; ++j)
      for (int i = 0; i < r; ++i) {
        if (!grid.IsCellOccupied(i, j, k) || c.label[index(i, j, k)] >= 0) continue;
        const int id = static_cast<int>(c.size.size());
        int64_t size = 0;
        stack.assign(1, index(i, j, k));
        c.label[index(i, j, k)] = id;
        while (!stack.empty()) {
          const int64_t q0 = stack.back();
          stack.pop_back();
          ++size;
          const int ci = static_cast<int>(q0 % r), cj = static_cast<int>((q0 / r) % r),
                    ck = static_cast<int>(q0 / (static_cast<int64_t>(r) * r));
          for (int dk = -1; dk <= 1; ++dk)
            for (int dj = -1; dj <= 1; ++dj)
              for (int di = -1; di <= 1; ++di) {
                const int a = ci + di, b = cj + dj, e = ck + dk;
                if (a < 0 || b < 0 || e < 0 || a >= r || b >= r || e >= r) continue;
                const int64_t q = index(a, b, e);
                if (c.label[q] >= 0 || !grid.IsCellOccupied(a, b, e)) continue;
                c.label[q] = id;
                stack.push_back(q);
              }
        }
        c.size.push_back(size);
      }
  return c;
}

// A copy of `grid` with only component `keep` occupied, dilated.
OccupancyGrid KeepComponent(const OccupancyGrid& grid, const Components& c, int keep, int dilation) {
  const int r = grid.resolution();
  auto index = [r](int i, int j, int k) { return i + static_cast<int64_t>(r) * (j + static_cast<int64_t>(r) * k); };
  OccupancyGrid out = grid;
  OccupancyGrid::State state = grid.GetState();
  std::fill(state.bits.begin(), state.bits.end(), 0ull);
  for (int k = 0; k < r; ++k)
    for (int j = 0; j < r; ++j)
      for (int i = 0; i < r; ++i) {
        if (c.label[index(i, j, k)] != keep) continue;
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

}  // namespace

bool PlantRegionOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (dilation < 0) return fail(fmt::format("plant region dilation must be >= 0 (got {})", dilation));
  if (!(min_component_fraction >= 0.0 && min_component_fraction <= 1.0)) {
    return fail(fmt::format("plant region min_component_fraction must be in [0, 1] (got {})",
                            min_component_fraction));
  }
  return true;
}

OccupancyGrid PlantOnlyGrid(const OccupancyGrid& grid, int dilation) {
  const Components c = LabelComponents(grid);
  if (c.size.empty()) return grid;
  const int best = static_cast<int>(std::max_element(c.size.begin(), c.size.end()) - c.size.begin());
  return KeepComponent(grid, c, best, dilation);
}

OccupancyGrid PlantOnlyGrid(const OccupancyGrid& grid, const Eigen::Vector3f& hint_in_unit,
                            const PlantRegionOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("plant region options", error);
  const Components c = LabelComponents(grid);
  if (c.size.empty()) return grid;
  const int64_t largest = *std::max_element(c.size.begin(), c.size.end());
  const double min_size = options.min_component_fraction * static_cast<double>(largest);
  // Squared distance (unit box) from the hint to each component's nearest cell centre.
  std::vector<double> nearest(c.size.size(), std::numeric_limits<double>::infinity());
  const int r = grid.resolution();
  for (int k = 0; k < r; ++k)
    for (int j = 0; j < r; ++j)
      for (int i = 0; i < r; ++i) {
        const int id = c.label[i + static_cast<int64_t>(r) * (j + static_cast<int64_t>(r) * k)];
        if (id < 0) continue;
        const Eigen::Vector3d centre = (Eigen::Vector3d(i, j, k) + Eigen::Vector3d::Constant(0.5)) / r;
        nearest[id] = std::min(nearest[id], (centre - hint_in_unit.cast<double>()).squaredNorm());
      }
  int best = -1;
  for (int id = 0; id < static_cast<int>(c.size.size()); ++id) {
    if (static_cast<double>(c.size[id]) < min_size) continue;
    if (best < 0 || nearest[id] < nearest[best] ||
        (nearest[id] == nearest[best] && c.size[id] > c.size[best])) {
      best = id;
    }
  }
  THROW_CHECK_GE(best, 0);  // the largest component always passes the size test
  return KeepComponent(grid, c, best, options.dilation);
}

std::optional<Eigen::Vector3d> LookAtPointInWorld(const std::vector<Rigid3>& cams_from_world) {
  if (cams_from_world.size() < 2) return std::nullopt;
  // Minimise Σ ‖(I − d dᵀ)(p − c)‖² over p: (Σ P) p = Σ P c with P = I − d dᵀ.
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const Rigid3& cam_from_world : cams_from_world) {
    const Eigen::Vector3d centre = CameraCenterInWorld(cam_from_world);
    const Eigen::Vector3d axis = (cam_from_world.rotation.conjugate() * Eigen::Vector3d::UnitZ()).normalized();
    const Eigen::Matrix3d p = Eigen::Matrix3d::Identity() - axis * axis.transpose();
    a += p;
    b += p * centre;
  }
  // Parallel axes leave a (near) null direction: the smallest eigenvalue of Σ P is then ≈ 0.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(a);
  if (eig.eigenvalues().minCoeff() < 1e-3 * static_cast<double>(cams_from_world.size())) {
    return std::nullopt;
  }
  return Eigen::Vector3d(a.ldlt().solve(b));
}

std::optional<Eigen::Vector3f> OccupiedBoxCenterInUnit(const OccupancyGrid& grid) {
  const int r = grid.resolution();
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1.0f), hi = Eigen::Vector3f::Zero();
  bool any = false;
  for (int k = 0; k < r; ++k)
    for (int j = 0; j < r; ++j)
      for (int i = 0; i < r; ++i)
        if (grid.IsCellOccupied(i, j, k)) {
          const Eigen::Vector3f c = (Eigen::Vector3f(i, j, k) + Eigen::Vector3f::Constant(0.5f)) / r;
          lo = lo.cwiseMin(c);
          hi = hi.cwiseMax(c);
          any = true;
        }
  if (!any) return std::nullopt;
  return Eigen::Vector3f(0.5f * (lo + hi));
}

PlantRegion FindPlantRegion(const OccupancyGrid& grid, const SceneBox& box,
                            const std::vector<Rigid3>& cams_from_world,
                            const PlantRegionOptions& options) {
  const std::optional<Eigen::Vector3d> look_at = LookAtPointInWorld(cams_from_world);
  Eigen::Vector3f hint_in_unit = Eigen::Vector3f::Constant(0.5f);
  if (look_at) {
    hint_in_unit = box.ToUnit(look_at->cast<float>());
  } else if (const auto centre = OccupiedBoxCenterInUnit(grid)) {
    hint_in_unit = *centre;
  }
  PlantRegion region{PlantOnlyGrid(grid, hint_in_unit, options),
                     box.ToWorld(hint_in_unit).cast<double>(), Eigen::Vector3d::Zero()};
  const Eigen::Vector3f centre_in_unit =
      OccupiedBoxCenterInUnit(region.grid).value_or(Eigen::Vector3f::Constant(0.5f));
  region.center_in_world = box.ToWorld(centre_in_unit).cast<double>();
  return region;
}

}  // namespace plantnerf::guidance
