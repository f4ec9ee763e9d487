#include "core/volume/sampling.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include "core/field/occupancy_grid.h"
#include "core/util/check.h"
#include "core/util/rng.h"
#include "core/util/threads.h"

namespace plantnerf {

namespace {

constexpr float kUnitLo[3] = {0.0f, 0.0f, 0.0f};
constexpr float kUnitHi[3] = {1.0f, 1.0f, 1.0f};

// Per-ray unit-box origin and direction (directions normalised; a zero direction misses).
struct UnitRay {
  float o[3];
  float d[3];
  float t_near = 0, t_far = 0;
  bool hit = false;
};

UnitRay MakeUnitRay(const float* origin_in_world, const float* dir_in_world, const SceneBox& box) {
  UnitRay u;
  const Eigen::Vector3f o =
      box.ToUnit(Eigen::Vector3f(origin_in_world[0], origin_in_world[1], origin_in_world[2]));
  Eigen::Vector3f d(dir_in_world[0], dir_in_world[1], dir_in_world[2]);
  const float norm = d.norm();
  if (norm > 0.0f && std::isfinite(norm)) d /= norm;
  for (int a = 0; a < 3; ++a) {
    u.o[a] = o[a];
    u.d[a] = d[a];
  }
  u.hit = norm > 0.0f && ClipRayToBox(u.o, u.d, kUnitLo, kUnitHi, &u.t_near, &u.t_far) &&
          u.t_far > u.t_near;
  if (!u.hit) u.t_near = u.t_far = 0.0f;
  return u;
}

// Fills per-ray fields and runs a two-pass (count, then write) sampler so the flat layout does
// not depend on threads. `count(r, ray)` returns the number of samples of ray r;
// `write(r, ray, first)` writes them starting at sample index `first`.
void TwoPass(int64_t n_rays, ThreadPool* pool, RaySamples* out,
             const std::function<int64_t(int64_t)>& count,
             const std::function<void(int64_t, int64_t)>& write) {
  out->offsets.assign(n_rays + 1, 0);
  auto for_rays = [&](const std::function<void(int64_t, int64_t)>& fn) {
    if (pool == nullptr || pool->num_threads() == 1 || n_rays < 64) {
      fn(0, n_rays);
    } else {
      pool->ParallelFor(0, n_rays, [&](int64_t b, int64_t e, int) { fn(b, e); });
    }
  };
  for_rays([&](int64_t b, int64_t e) {
    for (int64_t r = b; r < e; ++r) out->offsets[r + 1] = count(r);
  });
  for (int64_t r = 0; r < n_rays; ++r) out->offsets[r + 1] += out->offsets[r];
  const int64_t n = out->offsets[n_rays];
  out->positions.resize(3 * n);
  out->directions.resize(3 * n);
  out->t_start.resize(n);
  out->t_end.resize(n);
  for_rays([&](int64_t b, int64_t e) {
    for (int64_t r = b; r < e; ++r) write(r, out->offsets[r]);
  });
}

void WriteSample(RaySamples* out, int64_t s, const UnitRay& u, float t0, float t1) {
  const float tm = 0.5f * (t0 + t1);
  for (int a = 0; a < 3; ++a) {
    out->positions[3 * s + a] = std::clamp(u.o[a] + tm * u.d[a], 0.0f, 1.0f);
    out->directions[3 * s + a] = u.d[a];
  }
  out->t_start[s] = t0;
  out->t_end[s] = t1;
}

void SetRayFields(const std::vector<UnitRay>& rays, RaySamples* out) {
  const int64_t n = static_cast<int64_t>(rays.size());
  out->origins.resize(3 * n);
  out->t_near.resize(n);
  out->t_far.resize(n);
  for (int64_t r = 0; r < n; ++r) {
    for (int a = 0; a < 3; ++a) out->origins[3 * r + a] = rays[r].o[a];
    out->t_near[r] = rays[r].t_near;
    out->t_far[r] = rays[r].t_far;
  }
}

}  // namespace

SceneBox SceneBox::Containing(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, float margin) {
  SceneBox box;
  const Eigen::Vector3f size = (hi - lo).cwiseMax(0.0f);
  const float edge = std::max(size.maxCoeff() * (1.0f + 2.0f * margin), 1e-6f);
  const Eigen::Vector3f center = 0.5f * (lo + hi);
  box.min_in_world = center - Eigen::Vector3f::Constant(0.5f * edge);
  box.scale = edge;
  return box;
}

bool ClipRayToBox(const float origin[3], const float direction[3], const float lo[3],
                  const float hi[3], float* t_near, float* t_far) {
  float t0 = 0.0f, t1 = std::numeric_limits<float>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (!(std::isfinite(origin[a]) && std::isfinite(direction[a]))) return false;
    if (direction[a] == 0.0f) {
      if (origin[a] < lo[a] || origin[a] > hi[a]) return false;
      continue;
    }
    const float inv = 1.0f / direction[a];
    float ta = (lo[a] - origin[a]) * inv, tb = (hi[a] - origin[a]) * inv;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  *t_near = t0;
  *t_far = t1;
  return true;
}

bool MarchOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(step_size > 1e-6f && step_size <= 1.0f)) return fail("step_size must be in (1e-6, 1]");
  if (!(cone_angle >= 0.0f && cone_angle <= 1.0f)) return fail("cone_angle must be in [0, 1]");
  if (!(max_step_size >= step_size)) return fail("max_step_size must be >= step_size");
  if (max_samples_per_ray < 1) return fail("max_samples_per_ray must be >= 1");
  return true;
}

void MarchRays(const float* origins, const float* directions, int64_t n_rays, const SceneBox& box,
               const OccupancyGrid* grid, const MarchOptions& options, uint64_t seed,
               RaySamples* out, ThreadPool* pool) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("march options", error);
  std::vector<UnitRay> rays(n_rays);
  std::vector<float> start(n_rays, 0.0f);
  for (int64_t r = 0; r < n_rays; ++r) {
    rays[r] = MakeUnitRay(origins + 3 * r, directions + 3 * r, box);
    if (options.jitter) {
      Rng rng(DeriveSeed(seed, static_cast<uint64_t>(r)));
      start[r] = rng.Uniform();
    } else {
      start[r] = 0.5f;
    }
  }
  SetRayFields(rays, out);
  // Walks ray r and calls emit(t0, t1) for each kept step; returns the count.
  auto walk = [&](int64_t r, const std::function<void(float, float)>& emit) {
    const UnitRay& u = rays[r];
    if (!u.hit) return int64_t{0};
    int64_t kept = 0;
    auto step_at = [&](float t) {
      return options.cone_angle > 0.0f
                 ? std::clamp(options.cone_angle * t, options.step_size, options.max_step_size)
                 : options.step_size;
    };
    // The first step starts at t_near and is shortened by the jitter, so the step grid is
    // shifted per ray; its interval is [t_near, t_near + start·dt].
    float t = u.t_near;
    float dt = step_at(t) * start[r];
    if (dt <= 0.0f) dt = step_at(t);
    while (t < u.t_far && kept < options.max_samples_per_ray) {
      const float t1 = std::min(t + dt, u.t_far);
      const float tm = 0.5f * (t + t1);
      bool occupied = true;
      if (grid != nullptr) {
        occupied = grid->IsOccupied(u.o[0] + tm * u.d[0], u.o[1] + tm * u.d[1],
                                    u.o[2] + tm * u.d[2]);
      }
      if (occupied) {
        emit(t, t1);
        ++kept;
      }
      t = t1;
      dt = step_at(t);
    }
    return kept;
  };
  TwoPass(
      n_rays, pool, out, [&](int64_t r) { return walk(r, [](float, float) {}); },
      [&](int64_t r, int64_t first) {
        int64_t s = first;
        walk(r, [&](float t0, float t1) { WriteSample(out, s++, rays[r], t0, t1); });
      });
}

void SampleStratified(const float* origins, const float* directions, int64_t n_rays,
                      const SceneBox& box, int n_samples, bool jitter, uint64_t seed,
                      RaySamples* out, ThreadPool* pool) {
  THROW_CHECK_GT(n_samples, 0);
  std::vector<UnitRay> rays(n_rays);
  for (int64_t r = 0; r < n_rays; ++r)
    rays[r] = MakeUnitRay(origins + 3 * r, directions + 3 * r, box);
  SetRayFields(rays, out);
  TwoPass(
      n_rays, pool, out, [&](int64_t r) { return rays[r].hit ? int64_t{n_samples} : 0; },
      [&](int64_t r, int64_t first) {
        const UnitRay& u = rays[r];
        if (!u.hit) return;
        Rng rng(DeriveSeed(seed, static_cast<uint64_t>(r)));
        const float bin = (u.t_far - u.t_near) / n_samples;
        for (int i = 0; i < n_samples; ++i) {
          const float b0 = u.t_near + i * bin;
          const float b1 = i + 1 == n_samples ? u.t_far : u.t_near + (i + 1) * bin;
          WriteSample(out, first + i, u, b0, b1);
          // The position is at the jittered point inside the bin; the interval stays the bin.
          const float t = jitter ? b0 + rng.Uniform() * (b1 - b0) : 0.5f * (b0 + b1);
          for (int a = 0; a < 3; ++a)
            out->positions[3 * (first + i) + a] = std::clamp(u.o[a] + t * u.d[a], 0.0f, 1.0f);
        }
      });
}

void SampleImportance(const RaySamples& coarse, const float* coarse_weights, int n_fine,
                      bool jitter, uint64_t seed, RaySamples* fine, ThreadPool* pool) {
  THROW_CHECK_GE(n_fine, 0);
  const int64_t n_rays = coarse.NumRays();
  fine->origins = coarse.origins;
  fine->t_near = coarse.t_near;
  fine->t_far = coarse.t_far;
  auto points_of = [&](int64_t r, std::vector<float>* pts) {
    const int64_t b = coarse.offsets[r], e = coarse.offsets[r + 1];
    pts->clear();
    if (e <= b) return;
    for (int64_t i = b; i < e; ++i) pts->push_back(0.5f * (coarse.t_start[i] + coarse.t_end[i]));
    // Inverse-CDF sampling over the coarse intervals with weights (+ a small floor so a ray with
    // all-zero weights samples uniformly).
    const int64_t k = e - b;
    std::vector<double> cdf(k + 1, 0.0);
    for (int64_t i = 0; i < k; ++i)
      cdf[i + 1] = cdf[i] + std::max<double>(coarse_weights[b + i], 0.0) + 1e-5;
    Rng rng(DeriveSeed(seed, static_cast<uint64_t>(r)));
    for (int j = 0; j < n_fine; ++j) {
      const double u = (jitter ? (j + rng.UniformDouble()) : (j + 0.5)) / n_fine * cdf[k];
      const int64_t bin = std::clamp<int64_t>(
          std::upper_bound(cdf.begin(), cdf.end(), u) - cdf.begin() - 1, 0, k - 1);
      const double f = (u - cdf[bin]) / std::max(cdf[bin + 1] - cdf[bin], 1e-30);
      const float t0 = coarse.t_start[b + bin], t1 = coarse.t_end[b + bin];
      pts->push_back(static_cast<float>(t0 + std::clamp(f, 0.0, 1.0) * (t1 - t0)));
    }
    std::sort(pts->begin(), pts->end());
  };
  fine->offsets.assign(n_rays + 1, 0);
  for (int64_t r = 0; r < n_rays; ++r) {
    const int64_t k = coarse.offsets[r + 1] - coarse.offsets[r];
    fine->offsets[r + 1] = fine->offsets[r] + (k > 0 ? k + n_fine : 0);
  }
  const int64_t n = fine->offsets[n_rays];
  fine->positions.resize(3 * n);
  fine->directions.resize(3 * n);
  fine->t_start.resize(n);
  fine->t_end.resize(n);
  auto fill = [&](int64_t rb, int64_t re) {
    std::vector<float> pts;
    for (int64_t r = rb; r < re; ++r) {
      points_of(r, &pts);
      if (pts.empty()) continue;
      const int64_t first = fine->offsets[r];
      const int64_t cb = coarse.offsets[r];
      const float* o = coarse.origins.data() + 3 * r;
      const float* d = coarse.directions.data() + 3 * cb;
      const int64_t m = static_cast<int64_t>(pts.size());
      for (int64_t i = 0; i < m; ++i) {
        // Interval between midpoints of neighbouring points, bounded by the ray's extent.
        const float t0 = i == 0 ? coarse.t_near[r] : 0.5f * (pts[i - 1] + pts[i]);
        const float t1 = i + 1 == m ? coarse.t_far[r] : 0.5f * (pts[i] + pts[i + 1]);
        const int64_t s = first + i;
        for (int a = 0; a < 3; ++a) {
          fine->positions[3 * s + a] = std::clamp(o[a] + pts[i] * d[a], 0.0f, 1.0f);
          fine->directions[3 * s + a] = d[a];
        }
        fine->t_start[s] = t0;
        fine->t_end[s] = t1;
      }
    }
  };
  if (pool == nullptr || pool->num_threads() == 1 || n_rays < 64) {
    fill(0, n_rays);
  } else {
    pool->ParallelFor(0, n_rays, [&](int64_t b, int64_t e, int) { fill(b, e); });
  }
}

}  // namespace plantnerf
