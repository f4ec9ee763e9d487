// The camera convention of the whole project, pinned: the GL rasteriser and core/geometry rays
// agree on pixels, depth and silhouettes.
#include "render/rasterizer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/geometry/ray.h"
#include "core/synth/mesh_bvh.h"
#include "core/synth/plant.h"
#include "core/synth/raycast_render.h"
#include "core/synth/trajectory.h"
#include "core/util/check.h"
#include "render/synth_render.h"
#include "tests/render/render_testing.h"
#include "tests/testing.h"

namespace plantnerf::render {
namespace {

class RasterizerTest : public ::testing::TestWithParam<Backend> {};

TEST(RasterOptions, DefaultsAreValid) {
  std::string error;
  EXPECT_TRUE(RasterOptions().IsValid(&error)) << error;
  EXPECT_TRUE(SynthRenderOptions().IsValid(&error)) << error;
  RasterOptions bad;
  bad.msaa_samples = 0;
  EXPECT_FALSE(bad.IsValid(&error));
}

TEST_P(RasterizerTest, KnownSquareRendersExpectedPixels) {
  PLANTNERF_CONTEXT_OR_SKIP(context, GetParam());
  // A red square x, y in [-0.5, 0.5] at z = 2 in front of an identity camera (world = camera),
  // lit by ambient only so its colour is exact. fx = 100: it covers columns cx ± 25.
  TriangleMesh mesh;
  mesh.vertices = {{-0.5f, -0.5f, 2}, {0.5f, -0.5f, 2}, {0.5f, 0.5f, 2}, {-0.5f, 0.5f, 2}};
  mesh.faces = {{0, 1, 2}, {0, 2, 3}};
  mesh.vertex_colors.assign(4, Eigen::Vector3f(1.0f, 0.0f, 0.0f));
  mesh.face_labels = {3, 3};
  RasterOptions o;
  o.background = Eigen::Vector3f(0.0f, 0.0f, 1.0f);
  o.ambient = 1.0f;
  o.diffuse = 0.0f;
  o.backlight = 0.0f;
  o.msaa_samples = 1;
  const Camera camera = Camera::Pinhole(120, 80, 100, 100, 40, 30);  // off-centre principal point
  MeshRasterizer r(context.get(), 120, 80, o);
  r.SetMesh(mesh);
  std::vector<uint8_t> rgb, labels;
  std::vector<float> depth;
  r.RenderColor(camera, Rigid3(), &rgb);
  r.RenderLabelsDepth(camera, Rigid3(), &labels, &depth);
  auto px = [&](int col, int row) { return Eigen::Vector3i(rgb[3 * (row * 120 + col)], rgb[3 * (row * 120 + col) + 1], rgb[3 * (row * 120 + col) + 2]); };
  // Covered: columns 15..64 (centres 15.5 … 64.5 inside 40 ± 25), rows 5..54 (30 ± 25).
  EXPECT_EQ(px(15, 5), Eigen::Vector3i(255, 0, 0));
  EXPECT_EQ(px(64, 54), Eigen::Vector3i(255, 0, 0));
  EXPECT_EQ(px(14, 30), Eigen::Vector3i(0, 0, 255));
  EXPECT_EQ(px(65, 30), Eigen::Vector3i(0, 0, 255));
  EXPECT_EQ(px(40, 4), Eigen::Vector3i(0, 0, 255));
  EXPECT_EQ(px(40, 55), Eigen::Vector3i(0, 0, 255));
  int covered = 0;
  for (int i = 0; i < 120 * 80; ++i) covered += labels[i] == 3;
  EXPECT_EQ(covered, 50 * 50);
  EXPECT_FLOAT_EQ(depth[30 * 120 + 40], 2.0f);
  EXPECT_EQ(depth[0], 0.0f);
  EXPECT_EQ(labels[0], 0);
  // Row 0 is the top: a point with y < 0 (up in OpenCV axes) is in the upper rows.
  mesh.vertices = {{-0.5f, -0.5f, 2}, {0.5f, -0.5f, 2}, {0.5f, -0.2f, 2}, {-0.5f, -0.2f, 2}};
  r.SetMesh(mesh);
  r.RenderLabelsDepth(camera, Rigid3(), &labels, nullptr);
  EXPECT_EQ(labels[10 * 120 + 40], 3);
  EXPECT_EQ(labels[40 * 120 + 40], 0);
}

struct PlantScene {
  synth::SynthPlant plant;
  std::unique_ptr<synth::HandheldTrajectory> trajectory;
};

PlantScene MakeScene(synth::Species species, int width, int height) {
  PlantScene s;
  synth::PlantOptions po;
  po.species = species;
  po.seed = ::plantnerf::testing::kTestSeed;
  s.plant = synth::GeneratePlant(po);
  synth::TrajectoryOptions to;
  to.num_frames = 30;
  to.width = width;
  to.height = height;
  const auto box = s.plant.mesh.BoundingBox();
  s.trajectory = std::make_unique<synth::HandheldTrajectory>(to, box.center().cast<double>(), 0.5 * box.diagonal().norm());
  return s;
}

TEST_P(RasterizerTest, DepthAndSilhouetteAgreeWithCoreGeometryRays) {
  PLANTNERF_CONTEXT_OR_SKIP(context, GetParam());
  for (synth::Species species : synth::AllSpecies()) {
    const PlantScene scene = MakeScene(species, 240, 180);
    const Camera& camera = scene.trajectory->camera();
    MeshRasterizer r(context.get(), camera.width, camera.height);
    r.SetMesh(scene.plant.mesh);
    const synth::MeshBvh bvh(scene.plant.mesh);
    for (int frame : {0, 13}) {
      const Rigid3 cam_from_world = scene.trajectory->CamFromWorld(frame);
      std::vector<uint8_t> labels;
      std::vector<float> depth;
      r.RenderLabelsDepth(camera, cam_from_world, &labels, &depth);
      const Eigen::Vector3d axis = ViewingDirectionInWorld(cam_from_world);
      int both = 0, either = 0, label_agree = 0, depth_count = 0;
      double rel_err_sum = 0;
      for (int row = 0; row < camera.height; ++row) {
        for (int col = 0; col < camera.width; ++col) {
          const Ray ray = PixelRay(camera, cam_from_world, col + 0.5, row + 0.5);
          const synth::RayHit hit = bvh.Intersect(ray);
          const int i = row * camera.width + col;
          const bool gl = labels[i] != 0;
          if (gl || hit.hit) ++either;
          if (gl && hit.hit) {
            ++both;
            const double z_ray = hit.t * ray.direction.cast<double>().dot(axis);
            rel_err_sum += std::abs(depth[i] - z_ray) / z_ray;
            ++depth_count;
            label_agree += labels[i] == scene.plant.mesh.face_labels[hit.face];
          }
        }
      }
      ASSERT_GT(both, 500) << synth::SpeciesName(species);
      const double iou = static_cast<double>(both) / either;
      std::printf("%s frame %d: silhouette IoU %.5f, mean |depth error| %.5f %% of depth, %d px\n",
                  synth::SpeciesName(species).c_str(), frame, iou, 100.0 * rel_err_sum / depth_count, both);
      EXPECT_GE(iou, 0.99) << synth::SpeciesName(species) << " frame " << frame;
      EXPECT_LT(rel_err_sum / depth_count, 0.005) << synth::SpeciesName(species);
      EXPECT_GT(static_cast<double>(label_agree) / both, 0.99) << synth::SpeciesName(species);
    }
  }
}

TEST_P(RasterizerTest, SynthFramesAreDeterministicBlurredAndNoisy) {
  PLANTNERF_CONTEXT_OR_SKIP(context, GetParam());
  const PlantScene scene = MakeScene(synth::Species::kCompoundLeaf, 160, 120);
  SynthRenderOptions o;
  o.seed = 3;
  SynthRenderer a(context.get(), scene.plant, *scene.trajectory, o);
  SynthRenderer b(context.get(), scene.plant, *scene.trajectory, o);
  const SynthFrame fa = a.RenderFrame(5, true), fb = b.RenderFrame(5, true);
  EXPECT_EQ(fa.rgb, fb.rgb);
  EXPECT_EQ(fa.labels, fb.labels);
  EXPECT_EQ(fa.depth, fb.depth);
  o.seed = 4;
  SynthRenderer c(context.get(), scene.plant, *scene.trajectory, o);
  EXPECT_NE(c.RenderFrame(5, false).rgb, fa.rgb);
  // The background is the plain chosen colour up to the sensor noise.
  double bg_sum = 0;
  int bg_count = 0;
  for (size_t i = 0; i < fa.labels.size(); ++i) {
    if (fa.labels[i] == 0) {
      bg_sum += fa.rgb[3 * i + 1];
      ++bg_count;
    }
  }
  EXPECT_NEAR(bg_sum / bg_count, 255.0 * std::min(1.0, fa.exposure), 4.0);
  // Sharp and noiseless vs blurred: the frames differ; without blur/noise/exposure they match
  // a direct render.
  SynthRenderOptions clean;
  clean.motion_blur_samples = 1;
  clean.noise_std = 0;
  clean.shot_noise = 0;
  clean.exposure_variation = 0;
  SynthRenderer d(context.get(), scene.plant, *scene.trajectory, clean);
  std::vector<uint8_t> direct;
  d.rasterizer().RenderColor(scene.trajectory->camera(), scene.trajectory->CamFromWorld(5), &direct);
  EXPECT_EQ(d.RenderFrame(5, false).rgb, direct);
  EXPECT_NE(direct, fa.rgb);
  for (int i = 0; i < 30; ++i) EXPECT_NEAR(a.ExposureAt(i), 1.0, o.exposure_variation + 1e-9);
}

TEST_P(RasterizerTest, SynthCoverageIsTheBlurredFramesPlantMask) {
  PLANTNERF_CONTEXT_OR_SKIP(context, GetParam());
  const PlantScene scene = MakeScene(synth::Species::kRosette, 160, 120);
  SynthRenderOptions o;
  o.motion_blur_samples = 4;
  SynthRenderer r(context.get(), scene.plant, *scene.trajectory, o);
  EXPECT_TRUE(r.RenderFrame(5, true).coverage.empty());  // only when asked for
  const SynthFrame f = r.RenderFrame(5, true, true);
  ASSERT_EQ(f.coverage.size(), f.labels.size());
  size_t plant = 0, covered = 0, partial = 0;
  for (size_t i = 0; i < f.labels.size(); ++i) {
    plant += f.labels[i] != 0;
    covered += f.coverage[i] > 127;
    partial += f.coverage[i] > 0 && f.coverage[i] < 255;
  }
  ASSERT_GT(plant, 200u);
  EXPECT_NEAR(static_cast<double>(covered) / plant, 1.0, 0.3);
  EXPECT_GT(partial, 0u) << "sub-frames differ: blur and jitter give partial coverage";
  // One sub-frame without jitter: coverage is the labels' silhouette exactly.
  SynthRenderOptions sharp = o;
  sharp.motion_blur_samples = 1;
  sharp.jitter_antialias = false;
  SynthRenderer s(context.get(), scene.plant, *scene.trajectory, sharp);
  const SynthFrame g = s.RenderFrame(5, true, true);
  for (size_t i = 0; i < g.labels.size(); ++i) {
    ASSERT_EQ(g.coverage[i], g.labels[i] != 0 ? 255 : 0) << i;
  }
}

TEST_P(RasterizerTest, CpuRaycastRendererMatchesGl) {
  PLANTNERF_CONTEXT_OR_SKIP(context, GetParam());
  const PlantScene scene = MakeScene(synth::Species::kStrapLeaf, 200, 150);
  const Camera& camera = scene.trajectory->camera();
  const Rigid3 cam_from_world = scene.trajectory->CamFromWorld(7);
  RasterOptions o;
  o.msaa_samples = 1;
  MeshRasterizer r(context.get(), camera.width, camera.height, o);
  r.SetMesh(scene.plant.mesh);
  r.SetTexture(scene.plant.texture.width, scene.plant.texture.height, scene.plant.texture.rgb.data());
  std::vector<uint8_t> gl;
  r.RenderColor(camera, cam_from_world, &gl);
  const synth::MeshBvh bvh(scene.plant.mesh);
  const synth::RaycastImage cpu = synth::RaycastRender(scene.plant, bvh, camera, cam_from_world);
  double diff = 0;
  int count = 0;
  for (size_t i = 0; i < cpu.labels.size(); ++i) {
    if (cpu.labels[i] == 0) continue;
    for (int c = 0; c < 3; ++c) diff += std::abs(gl[3 * i + c] / 255.0 - cpu.rgb[3 * i + c]);
    count += 3;
  }
  ASSERT_GT(count, 1500);
  // Same shading model; differences come from texture filtering (GL mipmaps) and edge pixels.
  std::printf("CPU raycast vs GL: mean |rgb difference| %.4f over %d plant pixels\n", diff / count, count / 3);
  EXPECT_LT(diff / count, 0.03);
}

INSTANTIATE_TEST_SUITE_P(Backends, RasterizerTest, ::testing::Values(Backend::kOsMesa, Backend::kEgl),
                         [](const auto& info) { return BackendName(info.param); });

}  // namespace
}  // namespace plantnerf::render
