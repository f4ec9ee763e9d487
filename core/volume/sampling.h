// Ray sampling in the scene's unit box: ray–box clipping, stratified sampling, occupancy-guided
// marching with a fixed step (optionally growing with distance), and hierarchical coarse→fine
// importance sampling (paper preset).
//
// All t values and σ live in the UNIT BOX: the scene box is a cube, x_in_unit = (x_in_world −
// min_in_world) / scale, so directions stay unit and t_unit = t_world / scale. Depth in world
// units is t_unit · scale.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace plantnerf {

class OccupancyGrid;
class ThreadPool;

// The cube that the field's unit box [0,1]^3 covers in world coordinates.
struct SceneBox {
  Eigen::Vector3f min_in_world = Eigen::Vector3f::Zero();  // world point that maps to (0,0,0)
  float scale = 1.0f;  // world length of the cube's edge (> 0)

  // World point → unit-box point.
  Eigen::Vector3f ToUnit(const Eigen::Vector3f& x_in_world) const {
    return (x_in_world - min_in_world) / scale;
  }
  // Unit-box point → world point.
  Eigen::Vector3f ToWorld(const Eigen::Vector3f& x_in_unit) const {
    return min_in_world + scale * x_in_unit;
  }
  // The smallest cube containing the world box [lo, hi], grown by `margin` (fraction of size).
  static SceneBox Containing(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi,
                             float margin = 0.0f);
};

// Samples of a batch of rays, flat (see compositing.h): ray r owns [offsets[r], offsets[r+1]).
struct RaySamples {
  std::vector<int64_t> offsets;   // n_rays + 1
  std::vector<float> positions;   // n×3, in the unit box
  std::vector<float> directions;  // n×3, unit (world axes)
  std::vector<float> t_start;     // n, unit-box t
  std::vector<float> t_end;       // n
  std::vector<float> origins;     // n_rays×3: ray origins in the unit box
  std::vector<float> t_near;      // n_rays: entry into the unit box (0 if the origin is inside)
  std::vector<float> t_far;       // n_rays: exit; t_near == t_far == 0 for rays that miss

  // Number of rays.
  int64_t NumRays() const { return offsets.empty() ? 0 : static_cast<int64_t>(offsets.size()) - 1; }
  // Total number of samples.
  int64_t NumSamples() const { return offsets.empty() ? 0 : offsets.back(); }
};

// Slab test of origin + t·direction (t ≥ 0) against the box [lo, hi]; on a hit returns true with
// t_near = max(entry, 0) ≤ t_far. Zero direction components are handled; NaN input never hits.
bool ClipRayToBox(const float origin[3], const float direction[3], const float lo[3],
                  const float hi[3], float* t_near, float* t_far);

// Options of occupancy-guided marching.
struct MarchOptions {
  float step_size = 1.7320508f / 512.0f;  // base step in the unit box (√3/512: 512 steps across)
  float cone_angle = 0.0f;   // step grows to max(step_size, cone_angle·t) (0: fixed step)
  float max_step_size = 0.05f;  // cap of the grown step
  int max_samples_per_ray = 1024;  // hard cap per ray (> 0)
  bool jitter = true;        // random start offset per ray (training); false: deterministic
  // Validates the options; writes what is wrong to `error`.
  bool IsValid(std::string* error) const;
};

// Marches each world ray through the unit box, keeping the samples whose midpoints lie in
// occupied cells of `grid` (all samples when grid is null). Jitter is drawn from `seed` and the
// ray index, so results do not depend on threads. Rays that miss the box get no samples.
void MarchRays(const float* origins_in_world, const float* directions_in_world, int64_t n_rays,
               const SceneBox& box, const OccupancyGrid* grid, const MarchOptions& options,
               uint64_t seed, RaySamples* out, ThreadPool* pool = nullptr);

// Stratified sampling: n_samples equal bins over [t_near, t_far] of each ray in the unit box,
// one sample per bin (jittered uniformly inside the bin when `jitter`, else at the bin centre).
// The sample interval is the bin. Rays that miss get no samples.
void SampleStratified(const float* origins_in_world, const float* directions_in_world,
                      int64_t n_rays, const SceneBox& box, int n_samples, bool jitter,
                      uint64_t seed, RaySamples* out, ThreadPool* pool = nullptr);

// Hierarchical sampling (NeRF §5.2): draws n_fine t values per ray from the piecewise-constant
// PDF of the coarse weights over the coarse intervals (inverse CDF; deterministic evenly spaced
// quantiles when !jitter), merges them with the coarse samples' midpoints, sorts, and writes the
// union (n_coarse + n_fine samples per ray) as intervals between consecutive points (bounded by
// the ray's t_near / t_far). `coarse_weights` are the compositing weights of `coarse`.
void SampleImportance(const RaySamples& coarse, const float* coarse_weights, int n_fine,
                      bool jitter, uint64_t seed, RaySamples* fine, ThreadPool* pool = nullptr);

}  // namespace plantnerf
