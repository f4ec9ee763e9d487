// A plant on a black background must not train to an empty field (docs/results.md, "Dark
// backgrounds"). With the distortion term at full weight from step 0 the field lost all its
// density before the plant had formed (its colours were dark, so density no longer mattered to
// the photometric loss and only the distortion term acted on it), the occupancy grid pruned the
// scene, and the held-out PSNR stayed at the level of the all-black image. The fast preset now
// delays the distortion term (distortion_delay_steps, distortion_ramp_steps).
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <numbers>

#include "core/synth/mesh_bvh.h"
#include "core/synth/plant.h"
#include "core/synth/raycast_render.h"
#include "core/synth/trajectory.h"
#include "core/train/losses.h"
#include "core/train/presets.h"
#include "core/train/trainer.h"

namespace plantnerf::train {
namespace {

// `n` views of a synth rosette (seed 7) on a ring around it, `size`² pixels, black background.
model::TrainingData DarkPlant(int n, int size) {
  synth::PlantOptions po;
  po.seed = 7;
  po.texture_size = 128;
  const synth::SynthPlant plant = synth::GeneratePlant(po);
  const synth::MeshBvh bvh(plant.mesh);
  const Eigen::Vector3d lo = plant.traits.bbox_min, hi = plant.traits.bbox_max;
  const Eigen::Vector3d centre = 0.5 * (lo + hi);
  const double fov = 50.0 * std::numbers::pi / 180.0, f = 0.5 * size / std::tan(0.5 * fov);
  const double distance = 0.5 * (hi - lo).norm() / std::tan(0.5 * fov) / 0.8;
  const Camera camera = Camera::Pinhole(size, size, f, f, 0.5 * size, 0.5 * size);
  synth::RaycastOptions ro;
  ro.background = Eigen::Vector3f::Zero();
  ro.num_threads = 2;
  std::vector<model::ViewInput> views;
  for (int i = 0; i < n; ++i) {
    model::ViewInput in;
    in.name = "v" + std::to_string(i);
    in.camera = camera;
    in.cam_from_world = synth::LookAtCamFromWorld(centre, distance, 2.0 * std::numbers::pi * i / n,
                                                  i % 2 ? 0.3 : 0.7);
    const synth::RaycastImage img = synth::RaycastRender(plant, bvh, camera, in.cam_from_world, ro);
    in.image = Image(size, size, 3);
    in.image.pixels = img.rgb;
    views.push_back(std::move(in));
  }
  return model::TrainingData::FromImages(views, AlignedBox(lo, hi), {});
}

// Mean PSNR of the all-background (black) image against the held-out views.
double BlackImagePsnr(const model::TrainingData& data) {
  double se = 0.0, n = 0.0;
  for (int v : data.heldout_views()) {
    for (uint16_t q : data.views()[v].rgb) se += (q / 65535.0) * (q / 65535.0);
    n += double(data.views()[v].rgb.size());
  }
  return model::PsnrFromMse(se / n);
}

TEST(DarkBackground, PlantOnBlackTrainsToAFieldNotToTheBackground) {
  const model::TrainingData data = DarkPlant(16, 64);
  // (With {"distortion_delay_steps", 0}, {"distortion_ramp_steps", 0} added to these overrides,
  // the old behaviour, this ended at 23.02 dB against 23.42 dB for the all-black image.)
  const Json overrides = {{"iterations", 300}, {"eval_interval", 0}, {"threads", 2},
                          {"batch_rays", 1024}};
  Trainer trainer(ResolveRunConfig(LoadPreset("fast"), overrides, data), &data);
  const TrainSummary s = trainer.Run();
  const double black = BlackImagePsnr(data);
  std::cout << s.BriefReport() << " All-black image: " << black << " dB\n";
  EXPECT_GT(s.heldout_psnr, black + 3.0);
}

}  // namespace
}  // namespace plantnerf::train
