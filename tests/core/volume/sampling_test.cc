// Ray sampling: box clipping, marching with and without the occupancy grid, stratified and
// hierarchical sampling, rays that miss, determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/field/occupancy_grid.h"
#include "core/util/rng.h"
#include "core/util/threads.h"
#include "core/volume/compositing.h"
#include "core/volume/sampling.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {

const float kLo[3] = {0, 0, 0}, kHi[3] = {1, 1, 1};

TEST(ClipRayToBox, Cases) {
  float t0, t1;
  const float o1[3] = {-1.0f, 0.5f, 0.5f}, d1[3] = {1.0f, 0.0f, 0.0f};
  ASSERT_TRUE(ClipRayToBox(o1, d1, kLo, kHi, &t0, &t1));
  EXPECT_FLOAT_EQ(t0, 1.0f);
  EXPECT_FLOAT_EQ(t1, 2.0f);
  const float o2[3] = {0.5f, 0.5f, 0.5f};
  ASSERT_TRUE(ClipRayToBox(o2, d1, kLo, kHi, &t0, &t1));  // origin inside
  EXPECT_FLOAT_EQ(t0, 0.0f);
  EXPECT_FLOAT_EQ(t1, 0.5f);
  const float d_back[3] = {-1.0f, 0.0f, 0.0f};
  EXPECT_FALSE(ClipRayToBox(o1, d_back, kLo, kHi, &t0, &t1));  // box behind the origin
  const float o3[3] = {-1.0f, 1.5f, 0.5f};
  EXPECT_FALSE(ClipRayToBox(o3, d1, kLo, kHi, &t0, &t1));  // parallel, outside the slab
  const float o_nan[3] = {NAN, 0.5f, 0.5f};
  EXPECT_FALSE(ClipRayToBox(o_nan, d1, kLo, kHi, &t0, &t1));
}

TEST(SceneBox, ContainingIsACube) {
  const SceneBox box = SceneBox::Containing({0, 0, 0}, {2, 1, 4}, 0.0f);
  EXPECT_FLOAT_EQ(box.scale, 4.0f);
  EXPECT_TRUE(box.ToUnit({1, 0.5f, 2}).isApprox(Eigen::Vector3f(0.5f, 0.5f, 0.5f)));
  EXPECT_TRUE(box.ToWorld(box.ToUnit({0.3f, 0.2f, 0.1f})).isApprox(Eigen::Vector3f(0.3f, 0.2f, 0.1f)));
  std::string error;
  EXPECT_TRUE(MarchOptions().IsValid(&error)) << error;
  MarchOptions bad;
  bad.step_size = 0.0f;
  EXPECT_FALSE(bad.IsValid(&error));
}

// A few world rays: one through the centre, one diagonal, one that misses, one from inside.
struct Rays {
  std::vector<float> o, d;
  int64_t n = 0;
  void Add(Eigen::Vector3f origin, Eigen::Vector3f dir) {
    dir.normalize();
    for (int a = 0; a < 3; ++a) o.push_back(origin[a]), d.push_back(dir[a]);
    ++n;
  }
};

Rays TestRays(const SceneBox& box) {
  Rays r;
  const Eigen::Vector3f c = box.ToWorld({0.5f, 0.5f, 0.5f});
  r.Add(c + Eigen::Vector3f(-3 * box.scale, 0, 0), {1, 0, 0});
  r.Add(box.ToWorld({-0.5f, -0.5f, -0.5f}), {1, 1, 1});
  r.Add(c + Eigen::Vector3f(0, 3 * box.scale, 0), {1, 0, 0});  // misses
  r.Add(c, {0, 0, 1});
  return r;
}

TEST(MarchRays, CoversTheBoxInOrderedSteps) {
  SceneBox box;
  box.min_in_world = {-1, -2, 3};
  box.scale = 2.0f;
  Rays rays = TestRays(box);
  MarchOptions opt;
  opt.step_size = 1.0f / 64;
  RaySamples s;
  MarchRays(rays.o.data(), rays.d.data(), rays.n, box, nullptr, opt, 7, &s);
  ASSERT_EQ(s.NumRays(), 4);
  EXPECT_EQ(s.offsets[3] - s.offsets[2], 0);  // the miss
  EXPECT_NEAR(s.t_near[0], 2.5f, 1e-5);      // 3·scale − scale/2 in world = 2.5 unit lengths
  EXPECT_NEAR(s.t_far[0], 3.5f, 1e-5);
  for (int r : {0, 1, 3}) {
    const int64_t b = s.offsets[r], e = s.offsets[r + 1];
    ASSERT_GT(e - b, 10);
    EXPECT_FLOAT_EQ(s.t_start[b], s.t_near[r]);
    EXPECT_NEAR(s.t_end[e - 1], s.t_far[r], 1e-5);
    for (int64_t i = b; i < e; ++i) {
      EXPECT_LE(s.t_end[i] - s.t_start[i], opt.step_size * 1.0001f);
      if (i > b) EXPECT_FLOAT_EQ(s.t_start[i], s.t_end[i - 1]);
      for (int a = 0; a < 3; ++a) {
        EXPECT_GE(s.positions[3 * i + a], 0.0f);
        EXPECT_LE(s.positions[3 * i + a], 1.0f);
      }
    }
  }
  // Ray 0 crosses the box (length 1) in about 64 steps.
  EXPECT_NEAR(double(s.offsets[1] - s.offsets[0]), 64.0, 1.5);
}

TEST(MarchRays, DeterministicAndThreadIndependent) {
  SceneBox box;
  Rng rng(testing::kTestSeed);
  Rays rays;
  for (int i = 0; i < 500; ++i)
    rays.Add({-1.0f, rng.Uniform(), rng.Uniform()}, {1.0f, rng.Uniform() - 0.5f, rng.Uniform() - 0.5f});
  MarchOptions opt;
  opt.cone_angle = 0.004f;
  RaySamples a, b, c, d;
  ThreadPool pool(2);
  MarchRays(rays.o.data(), rays.d.data(), rays.n, box, nullptr, opt, 1, &a);
  MarchRays(rays.o.data(), rays.d.data(), rays.n, box, nullptr, opt, 1, &b, &pool);
  MarchRays(rays.o.data(), rays.d.data(), rays.n, box, nullptr, opt, 2, &c);
  EXPECT_EQ(a.t_start, b.t_start);
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_NE(a.t_start, c.t_start);  // other jitter
  opt.jitter = false;
  MarchRays(rays.o.data(), rays.d.data(), rays.n, box, nullptr, opt, 3, &d);
  MarchRays(rays.o.data(), rays.d.data(), rays.n, box, nullptr, opt, 4, &c);
  EXPECT_EQ(d.t_start, c.t_start);  // no jitter: the seed does not matter
}

TEST(MarchRays, SkipsEmptyCellsAndCapsSamples) {
  OccupancyGridOptions go;
  go.resolution = 16;
  go.density_threshold = 1.0f;
  go.min_occupied_fraction = 1.0f / 4096;
  OccupancyGrid grid(go);
  std::vector<float> ema(16 * 16 * 16, 0.0f);
  for (int k = 6; k < 10; ++k)
    for (int j = 6; j < 10; ++j)
      for (int i = 6; i < 10; ++i) ema[grid.CellIndex(i, j, k)] = 5.0f;
  grid.SetDensityEma(ema);
  ASSERT_EQ(grid.NumOccupied(), 64);
  SceneBox box;
  Rays rays = TestRays(box);
  MarchOptions opt;
  opt.step_size = 1.0f / 128;
  RaySamples full, skipped;
  MarchRays(rays.o.data(), rays.d.data(), rays.n, box, nullptr, opt, 1, &full);
  MarchRays(rays.o.data(), rays.d.data(), rays.n, box, &grid, opt, 1, &skipped);
  EXPECT_LT(skipped.NumSamples(), full.NumSamples() / 2);
  EXPECT_GT(skipped.offsets[1], 0);  // the central ray crosses the blob
  for (int64_t i = 0; i < skipped.NumSamples(); ++i) {
    const float* p = &skipped.positions[3 * i];
    EXPECT_TRUE(grid.IsOccupied(p[0], p[1], p[2]) || p[0] == 1.0f || p[1] == 1.0f || p[2] == 1.0f);
  }
  opt.max_samples_per_ray = 5;
  RaySamples capped;
  MarchRays(rays.o.data(), rays.d.data(), rays.n, box, nullptr, opt, 1, &capped);
  for (int r = 0; r < 4; ++r) EXPECT_LE(capped.offsets[r + 1] - capped.offsets[r], 5);
}

// Rays that miss the box composite to the background with no samples and so no gradients.
TEST(MarchRays, MissingRaysGiveBackgroundAndNoGradient) {
  SceneBox box;
  Rays rays;
  rays.Add({5, 5, 5}, {1, 0, 0});
  rays.Add({-1, 0.5f, 0.5f}, {-1, 0, 0});
  RaySamples s;
  MarchRays(rays.o.data(), rays.d.data(), rays.n, box, nullptr, MarchOptions(), 1, &s);
  EXPECT_EQ(s.NumSamples(), 0);
  CompositeInput in;
  in.offsets = s.offsets.data();
  in.n_rays = s.NumRays();
  in.background[0] = 1.0f;
  in.background[1] = 0.5f;
  in.background[2] = 0.25f;
  in.beta_min = 0.01f;
  RayOutput out;
  CompositeForward(in, &out);
  for (int r = 0; r < 2; ++r) {
    EXPECT_EQ(out.rgb[3 * r], 1.0f);
    EXPECT_EQ(out.rgb[3 * r + 2], 0.25f);
    EXPECT_EQ(out.u_al[r], 0.01f);
    EXPECT_EQ(out.opacity[r], 0.0f);
  }
  std::vector<float> g(6, 1.0f);
  CompositeGrad grad;
  grad.d_rgb = g.data();
  SampleGrad sg;
  CompositeBackward(in, out, grad, &sg);
  EXPECT_TRUE(sg.d_sigma.empty());
}

TEST(SampleStratified, OneSamplePerBin) {
  SceneBox box;
  Rays rays = TestRays(box);
  RaySamples s;
  SampleStratified(rays.o.data(), rays.d.data(), rays.n, box, 16, true, 3, &s);
  EXPECT_EQ(s.offsets, (std::vector<int64_t>{0, 16, 32, 32, 48}));
  for (int r : {0, 1, 3}) {
    const float bin = (s.t_far[r] - s.t_near[r]) / 16;
    for (int i = 0; i < 16; ++i) {
      const int64_t k = s.offsets[r] + i;
      EXPECT_NEAR(s.t_start[k], s.t_near[r] + i * bin, 1e-5);
      EXPECT_NEAR(s.t_end[k] - s.t_start[k], bin, 1e-5);
    }
  }
}

TEST(SampleImportance, ConcentratesWhereTheWeightIs) {
  SceneBox box;
  Rays rays = TestRays(box);
  RaySamples coarse, fine;
  SampleStratified(rays.o.data(), rays.d.data(), rays.n, box, 32, false, 1, &coarse);
  // All weight in bin 20 of each ray.
  std::vector<float> w(coarse.NumSamples(), 0.0f);
  for (int r = 0; r < coarse.NumRays(); ++r)
    if (coarse.offsets[r + 1] > coarse.offsets[r]) w[coarse.offsets[r] + 20] = 1.0f;
  SampleImportance(coarse, w.data(), 64, true, 5, &fine);
  EXPECT_EQ(fine.offsets, (std::vector<int64_t>{0, 96, 192, 192, 288}));
  for (int r : {0, 1, 3}) {
    const float lo = coarse.t_start[coarse.offsets[r] + 20], hi = coarse.t_end[coarse.offsets[r] + 20];
    int inside = 0;
    for (int64_t i = fine.offsets[r]; i < fine.offsets[r + 1]; ++i) {
      const float tm = 0.5f * (fine.t_start[i] + fine.t_end[i]);
      inside += tm >= lo && tm <= hi;
      if (i > fine.offsets[r]) EXPECT_LE(fine.t_start[i - 1], fine.t_start[i]);
      EXPECT_LE(fine.t_start[i], fine.t_end[i]);
    }
    EXPECT_GE(inside, 55) << r;  // 64 fine samples (minus the uniform floor) plus the coarse one
  }
}

}  // namespace
}  // namespace plantnerf
