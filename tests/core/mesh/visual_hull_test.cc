// The visual hull from masks (a sphere and a thin stem seen by a ring of cameras with exact
// masks: it contains the object and is within a computed bound of it), its fallbacks, the
// distance transform, the vertices-outside-masks measure, the footprint voxel rule, the mesh
// grid on a given region with the density zeroed outside a keep predicate, and the automatic iso
// ladder (one piece, a height target, the masks' stop); prepared views on a pool match the serial
// path.
#include "core/mesh/visual_hull.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/mesh/extract.h"
#include "core/mesh/footprint.h"
#include "core/util/rng.h"
#include "tests/core/mesh/analytic_field.h"
#include "tests/core/train/synthetic_scene.h"
#include "tests/testing.h"

namespace plantnerf::mesh {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kSize = 200;      // image side in pixels
constexpr double kFocal = 200;  // pixels
constexpr double kDistance = 4;  // camera distance to the origin

// A camera at `centre` looking at the origin, world +z up (OpenCV axes).
Rigid3 LookAtOrigin(const Eigen::Vector3d& centre) {
  return train::scene::LookAt(centre, Eigen::Vector3d::Zero());
}

// `n` cameras on a horizontal ring of radius kDistance around the origin.
std::vector<MaskedView> Ring(int n) {
  std::vector<MaskedView> views;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * kPi * i / n;
    MaskedView v;
    v.camera = Camera::Pinhole(kSize, kSize, kFocal, kFocal, kSize / 2.0, kSize / 2.0);
    v.cam_from_world = LookAtOrigin(kDistance * Eigen::Vector3d(std::cos(a), std::sin(a), 0));
    views.push_back(v);
  }
  return views;
}

// The exact mask of a ball of radius r at the origin: pixels whose centre ray meets the ball.
void DrawSphere(std::vector<MaskedView>* views, double r) {
  for (MaskedView& v : *views) {
    v.mask = Mask(kSize, kSize);
    const Eigen::Vector3d c = v.cam_from_world * Eigen::Vector3d::Zero();
    for (int j = 0; j < kSize; ++j)
      for (int i = 0; i < kSize; ++i) {
        const Eigen::Vector3d d = v.camera.Unproject(Eigen::Vector2d(i + 0.5, j + 0.5)).normalized();
        const double along = c.dot(d);
        if ((c - along * d).norm() <= r) v.mask.pixels[static_cast<size_t>(j) * kSize + i] = 255;
      }
  }
}

// The mask of a vertical segment (0, 0, ±h): the pixels its points project into (1 px wide).
void DrawStem(std::vector<MaskedView>* views, double h) {
  for (MaskedView& v : *views) {
    v.mask = Mask(kSize, kSize);
    for (int s = 0; s <= 4000; ++s) {
      const Eigen::Vector3d x(0, 0, -h + 2 * h * s / 4000.0);
      const Eigen::Vector2d p = v.camera.Project(v.cam_from_world * x);
      const int i = static_cast<int>(p.x()), j = static_cast<int>(p.y());
      if (i >= 0 && j >= 0 && i < kSize && j < kSize) v.mask.pixels[static_cast<size_t>(j) * kSize + i] = 255;
    }
  }
}

AlignedBox SceneBox2() { return AlignedBox(Eigen::Vector3d::Constant(-1.5), Eigen::Vector3d::Constant(1.5)); }

TEST(VisualHull, SphereIsContainedAndTight) {
  const double r = 0.5;
  const int n = 24;
  std::vector<MaskedView> views = Ring(n);
  DrawSphere(&views, r);
  VisualHullOptions o;
  o.min_inside_fraction = 1.0;
  o.occupancy_dilation = 0;
  o.margin = 0.0;
  const VisualHull hull = ComputeVisualHull(views, SceneBox2(), o);
  ASSERT_TRUE(hull.ok) << hull.reason;
  EXPECT_EQ(hull.views_with_masks, n);
  // Contains: every point of the ball (surface samples and the centre).
  Rng rng(testing::kTestSeed);
  int missed = 0;
  for (int s = 0; s < 2000; ++s) {
    Eigen::Vector3d u(rng.Normal(), rng.Normal(), rng.Normal());
    if (!hull.Contains(r * u.normalized() * 0.999)) ++missed;
  }
  EXPECT_EQ(missed, 0);
  EXPECT_TRUE(hull.Contains(Eigen::Vector3d::Zero()));
  // Tight: a cell passes a view when it lies within ρ of the ball's silhouette cone, ρ = r + the
  // cell's half-diagonal + (growth + two half pixel diagonals) at the farthest depth; the wedges
  // of n ring views bound the horizontal reach by ρ / cos(π / n), each cone bounds |z| by
  // (D + that) · tan(asin(ρ / D)).
  const double rho = r + 0.5 * std::sqrt(3.0) * hull.cell + (o.dilate_px + 1.42) * (kDistance + 1.5 * r) / kFocal;
  const double bound_xy = rho / std::cos(kPi / n);
  const double bound_z = (kDistance + bound_xy) * rho / std::sqrt(kDistance * kDistance - rho * rho);
  double max_xy = 0, max_z = 0;
  for (int k = 0; k < hull.nz; ++k)
    for (int j = 0; j < hull.ny; ++j)
      for (int i = 0; i < hull.nx; ++i) {
        if (!hull.occupied[i + static_cast<size_t>(hull.nx) * (j + static_cast<size_t>(hull.ny) * k)]) continue;
        const Eigen::Vector3d c = hull.origin + hull.cell * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5);
        max_xy = std::max(max_xy, c.head<2>().norm());
        max_z = std::max(max_z, std::abs(c.z()));
      }
  EXPECT_GT(max_xy, r);
  EXPECT_LE(max_xy, bound_xy);
  EXPECT_LE(max_z, bound_z);
  // The plant box holds the ball and is not much bigger.
  EXPECT_TRUE(hull.plant_box.Contains(Eigen::Vector3d::Constant(-r * 0.999)));
  EXPECT_TRUE(hull.plant_box.Contains(Eigen::Vector3d::Constant(r * 0.999)));
  EXPECT_LE(hull.plant_box.Size().x(), 2 * bound_xy + 2 * hull.cell);
  EXPECT_LE(hull.plant_box.Size().z(), 2 * bound_z + 2 * hull.cell);
  // Hull volume: at least the ball's, at most the bound's cylinder.
  const double volume = hull.fine_plant_cells * std::pow(hull.cell, 3);
  EXPECT_GE(volume, 4.0 / 3.0 * kPi * r * r * r);
  EXPECT_LE(volume, kPi * bound_xy * bound_xy * 2 * bound_z);
}

TEST(VisualHull, ThinStemKeepsItsCells) {
  std::vector<MaskedView> views = Ring(16);
  DrawStem(&views, 0.8);
  const VisualHull hull = ComputeVisualHull(views, SceneBox2());
  ASSERT_TRUE(hull.ok) << hull.reason;
  // The stem is far thinner than a cell (~1 px vs 1.6 / 160 · 50 px), yet every point is kept.
  for (double z = -0.79; z <= 0.79; z += 0.01) EXPECT_TRUE(hull.Contains(Eigen::Vector3d(0, 0, z))) << z;
  EXPECT_FALSE(hull.Contains(Eigen::Vector3d(0.3, 0, 0)));
  EXPECT_LT(hull.plant_box.Size().x(), 0.3);
  EXPECT_GT(hull.plant_box.Size().z(), 1.6);
}

TEST(VisualHull, FallsBackWithoutUsableMasks) {
  std::vector<MaskedView> views = Ring(8);
  VisualHull none = ComputeVisualHull(views, SceneBox2());
  EXPECT_FALSE(none.ok);
  EXPECT_NE(none.reason.find("no frame has a plant mask"), std::string::npos) << none.reason;
  for (MaskedView& v : views) v.mask = Mask(kSize, kSize);  // masks with no plant pixel
  VisualHull empty = ComputeVisualHull(views, SceneBox2());
  EXPECT_FALSE(empty.ok);
  EXPECT_NE(empty.reason.find("empty"), std::string::npos) << empty.reason;
  for (MaskedView& v : views) std::fill(v.mask.pixels.begin(), v.mask.pixels.end(), 255);  // all plant
  VisualHull full = ComputeVisualHull(views, SceneBox2());
  EXPECT_FALSE(full.ok);
  EXPECT_NE(full.reason.find("fills"), std::string::npos) << full.reason;
  EXPECT_FALSE(full.Contains(Eigen::Vector3d::Zero()));
}

TEST(VisualHull, FramesWithoutMasksAreIgnored) {
  std::vector<MaskedView> views = Ring(24);
  DrawSphere(&views, 0.5);
  for (size_t i = 0; i < views.size(); i += 3) views[i].mask = Mask();
  const VisualHull hull = ComputeVisualHull(views, SceneBox2());
  ASSERT_TRUE(hull.ok) << hull.reason;
  EXPECT_EQ(hull.views_with_masks, 16);
  EXPECT_TRUE(hull.Contains(Eigen::Vector3d(0.49, 0, 0)));
  EXPECT_FALSE(hull.Contains(Eigen::Vector3d(0.8, 0, 0)));
}

TEST(VisualHull, DistanceTransformIsExact) {
  Mask m(37, 23);
  Rng rng(testing::kTestSeed);
  for (auto& p : m.pixels) p = rng.Uniform() < 0.02 ? 255 : 0;
  m.pixels[5] = 255;
  const std::vector<float> d = MaskDistanceTransform(m);
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x) {
      double best = 1e30;
      for (int v = 0; v < m.height; ++v)
        for (int u = 0; u < m.width; ++u)
          if (m.at(u, v)) best = std::min(best, std::hypot(u - x, v - y));
      ASSERT_NEAR(d[static_cast<size_t>(y) * m.width + x], best, 1e-3) << x << "," << y;
    }
}

TEST(VisualHull, VerticesOutsideMasks) {
  std::vector<MaskedView> views = Ring(12);
  DrawSphere(&views, 0.5);
  std::vector<Eigen::Vector3f> vertices;
  Rng rng(testing::kTestSeed);
  for (int s = 0; s < 70; ++s) {  // on the sphere: inside every mask
    Eigen::Vector3f u(rng.Normal(), rng.Normal(), rng.Normal());
    vertices.push_back(0.5f * u.normalized());
  }
  for (int s = 0; s < 30; ++s) vertices.emplace_back(0, 0, 0.9f + 0.01f * s);  // above: outside every mask
  vertices.emplace_back(0, 0, 50.0f);  // seen by no camera (outside every image): not counted
  const OutsideMasksSummary o = VerticesOutsideMasks(vertices, views);
  EXPECT_EQ(o.vertices, 100);
  EXPECT_EQ(o.outside, 30);
  EXPECT_NEAR(o.Fraction(), 0.3, 1e-12);
  // (1, 0, 0) projects into the ball from the views along ±x only: inside both of those, outside
  // in 10 of the 12 ring views.
  std::vector<MaskedView> two = {views[0], views[6]};
  EXPECT_EQ(VerticesOutsideMasks({Eigen::Vector3f(1.0f, 0, 0)}, two).outside, 0);
  EXPECT_EQ(VerticesOutsideMasks({Eigen::Vector3f(1.0f, 0, 0)}, views).outside, 1);
}

// The prepared views (distance transforms once) on a pool give the same hull and count as the
// single-threaded path.
TEST(VisualHull, PreparedViewsOnAPoolMatchTheSerialPath) {
  std::vector<MaskedView> views = Ring(12);
  DrawSphere(&views, 0.5);
  views.push_back(views[0]);
  views.back().mask = Mask();  // a frame without a mask is left out
  ThreadPool pool(3);
  const std::vector<PreparedMaskView> prepared = PrepareMaskViews(views, &pool);
  ASSERT_EQ(prepared.size(), 12u);
  const AlignedBox box(Eigen::Vector3d::Constant(-1), Eigen::Vector3d::Constant(1));
  const VisualHull serial = ComputeVisualHull(views, box);
  const VisualHull parallel = ComputeVisualHull(prepared, box, VisualHullOptions{}, &pool);
  ASSERT_TRUE(serial.ok);
  EXPECT_EQ(parallel.coarse_plant_cells, serial.coarse_plant_cells);
  EXPECT_EQ(parallel.fine_plant_cells, serial.fine_plant_cells);
  EXPECT_EQ(parallel.occupied, serial.occupied);
  std::vector<Eigen::Vector3f> vertices;
  for (int s = 0; s < 40; ++s) vertices.emplace_back(0, 0, 0.02f * s);
  const OutsideMasksSummary a = VerticesOutsideMasks(vertices, views);
  const OutsideMasksSummary b = VerticesOutsideMasks(vertices, prepared, 2.0, &pool);
  EXPECT_EQ(b.vertices, a.vertices);
  EXPECT_EQ(b.outside, a.outside);
  EXPECT_GT(a.outside, 0);
}

TEST(Footprint, MedianOfDistanceOverFocal) {
  const Camera cam = Camera::Pinhole(100, 100, 1000, 1000, 50, 50);
  std::vector<Camera> cameras = {cam, cam, cam};
  std::vector<Rigid3> poses = {LookAtOrigin({100, 0, 0}), LookAtOrigin({0, 300, 0}), LookAtOrigin({0, -200, 0})};
  // Distances 100, 300, 200 over f = 1000 / 2 (downscale 2): median 200 / 500.
  EXPECT_NEAR(MedianPixelFootprint(cameras, poses, Eigen::Vector3d::Zero(), 2.0), 0.4, 1e-12);
  EXPECT_NEAR(MedianPixelFootprint(cameras, poses, Eigen::Vector3d::Zero(), 1.0), 0.2, 1e-12);
  cameras.push_back(cam);
  poses.push_back(LookAtOrigin({0, 0, 400}));  // even count: mean of 200 and 300
  EXPECT_NEAR(MedianPixelFootprint(cameras, poses, Eigen::Vector3d::Zero(), 1.0), 0.25, 1e-12);
  EXPECT_EQ(MedianPixelFootprint({}, {}, Eigen::Vector3d::Zero()), 0.0);
}

TEST(ExtractOnRegion, VoxelSizeRegionAndKeep) {
  testing::AnalyticField field;  // plant ball at x 0.4, floater ball at x 0.78 (unit box)
  SceneBox box;
  box.min_in_world = Eigen::Vector3f(-1, -1, -1);
  box.scale = 2.0f;
  MeshOptions o;
  o.iso = 25.0f;
  o.mc_passes = 2;
  o.filter = false;
  o.region_in_world = AlignedBox(Eigen::Vector3d(-1, -1, -1), Eigen::Vector3d(1, 1, 1));
  o.voxel_size = 0.02;  // 100 cells along 2 world units
  const MeshResult both = ExtractMesh(field, nullptr, box, o);
  EXPECT_NEAR(both.summary.voxel_size, 0.02, 1e-6);
  EXPECT_NEAR(both.summary.grid_nx, 103, 1);
  ASSERT_GT(both.unfiltered.NumFaces(), 0u);
  // Keep only the plant ball's half: the floater's faces go.
  o.keep_in_world = [](const Eigen::Vector3f& x) { return x.x() < 0.2f; };
  const MeshResult kept = ExtractMesh(field, nullptr, box, o);
  EXPECT_GT(kept.summary.points_outside_keep, 0);
  EXPECT_LT(kept.unfiltered.NumFaces(), both.unfiltered.NumFaces());
  for (const Eigen::Vector3f& v : kept.unfiltered.vertices) EXPECT_LT(v.x(), 0.25f);
  // A region: only the floater's side.
  o.keep_in_world = nullptr;
  o.region_in_world = AlignedBox(Eigen::Vector3d(0.2, -1, -1), Eigen::Vector3d(1, 1, 1));
  const MeshResult right = ExtractMesh(field, nullptr, box, o);
  for (const Eigen::Vector3f& v : right.unfiltered.vertices) EXPECT_GT(v.x(), 0.15f);
  // Caps: a voxel too fine for the 1024-point side, and for the point budget.
  o.voxel_size = 1e-4;
  o.max_grid_points = int64_t{1} << 20;
  o.region_in_world = AlignedBox(Eigen::Vector3d(0.2, -0.1, -0.1), Eigen::Vector3d(1, 0.1, 0.1));
  const MeshResult capped = ExtractMesh(field, nullptr, box, o);
  EXPECT_NE(capped.summary.grid_note.find("1024-point side"), std::string::npos) << capped.summary.grid_note;
  EXPECT_NE(capped.summary.grid_note.find("budget"), std::string::npos) << capped.summary.grid_note;
  EXPECT_LE(int64_t{capped.summary.grid_nx - 3} * (capped.summary.grid_ny - 3) * (capped.summary.grid_nz - 3),
            o.max_grid_points);
}

// The analytic plant and floater balls joined by a thin rod of low density (5, unit-box units).
class BridgedField : public testing::AnalyticField {
 public:
  void DensityOnly(const float* positions, int64_t n, float* sigma) const override {
    AnalyticField::DensityOnly(positions, n, sigma);
    for (int64_t i = 0; i < n; ++i) {
      const float* x = positions + 3 * i;
      const float r = std::hypot(x[1] - 0.5f, x[2] - 0.5f);
      if (x[0] > 0.5f && x[0] < 0.72f && r < 0.025f) sigma[i] = std::max(sigma[i], 5.0f);
    }
  }
};

TEST(ExtractOnRegion, AutomaticIsoWalksDownUntilOnePiece) {
  BridgedField field;
  SceneBox box;
  box.min_in_world = Eigen::Vector3f(-1, -1, -1);
  box.scale = 2.0f;
  MeshOptions o;
  o.mc_passes = 2;
  o.filter = false;
  o.region_in_world = AlignedBox(Eigen::Vector3d(-1, -1, -1), Eigen::Vector3d(1, 1, 1));
  o.voxel_size = 0.02;  // spacing 0.01 in the unit box: ln 2 / spacing ≈ 69, far above the rod's 5
  o.connected_fraction = 0.0;  // ln 2 / spacing as is: two balls
  const MeshResult plain = ExtractMesh(field, nullptr, box, o);
  EXPECT_NEAR(plain.summary.iso, std::log(2.0) / 0.01, 0.5);
  EXPECT_LT(LargestComponentFraction(plain.unfiltered), 0.9);
  // The ladder: rungs ln 2 / (k · 0.01) stay above 5 up to k = 11.3; k = 16 (4.33) joins the rod.
  o.connected_fraction = 0.9;
  const MeshResult joined = ExtractMesh(field, nullptr, box, o);
  EXPECT_NEAR(joined.summary.iso, std::log(2.0) / 0.16, 0.05) << joined.summary.iso_note;
  EXPECT_GT(LargestComponentFraction(joined.unfiltered), 0.99);
  EXPECT_EQ(joined.summary.iso_trials.size(), 9u);
  // A height target the plant cannot reach: every rung is tried, the best one is kept.
  o.up_in_world = Eigen::Vector3f::UnitZ();
  o.connected_height = 10.0;
  const MeshResult tall = ExtractMesh(field, nullptr, box, o);
  EXPECT_EQ(tall.summary.iso_trials.size(), 11u);
  EXPECT_NE(tall.summary.iso_note.find("no rung reached"), std::string::npos) << tall.summary.iso_note;
  // Masks that disown every rung below iso 10 stop the ladder before the rod joins.
  o.connected_height = 0.0;
  int calls = 0;
  o.outside_fraction = [&](const std::vector<Eigen::Vector3f>& vertices) {
    ++calls;
    return calls <= 6 && !vertices.empty() ? 0.01 : 0.5;  // rungs 1–6 (iso ≥ 12.3): 1 %
  };
  const MeshResult stopped = ExtractMesh(field, nullptr, box, o);
  EXPECT_EQ(calls, 7);
  EXPECT_GT(stopped.summary.iso, 10.0);
  EXPECT_LT(LargestComponentFraction(stopped.unfiltered), 0.9);
  EXPECT_NE(stopped.summary.iso_note.find("stopped by the masks"), std::string::npos) << stopped.summary.iso_note;
}

}  // namespace
}  // namespace plantnerf::mesh
