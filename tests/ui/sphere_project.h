// A small trainable project for the live-training tests: the synthetic sphere scene of
// tests/core/train on a WHITE background (like the synth plants), `views` frames of size × size
// pixels under <project>/frames with <project>/poses/transforms.json, and a preset file (the fast
// preset with a short occupancy warm-up and a coarse march, so a test trains in seconds).
#pragma once

#include <filesystem>
#include <string>

#include "core/io/dataset.h"
#include "core/io/image.h"
#include "core/io/transforms_json.h"
#include "core/train/presets.h"
#include "tests/core/train/synthetic_scene.h"

namespace plantnerf::ui::testing {

// Writes the project; returns the preset file's path (<project>/quick.json).
inline std::filesystem::path WriteSphereProject(const std::filesystem::path& project, int views,
                                                int size) {
  namespace fs = std::filesystem;
  namespace sc = train::scene;
  fs::remove_all(project);
  fs::create_directories(project / "frames");
  fs::create_directories(project / "poses");
  Dataset dataset;
  dataset.cameras.push_back(
      Camera::Pinhole(size, size, 1.1 * size, 1.1 * size, 0.5 * size, 0.5 * size));
  dataset.bounds = sc::SphereBounds();
  const auto spheres = sc::DefaultSpheres();
  for (int v = 0; v < views; ++v) {
    const double angle = 2.0 * 3.14159265358979 * v / views;
    const double height = (v % 2 == 0) ? 0.8 : -0.4;
    DatasetFrame f;
    f.name = "frame" + std::to_string(v);
    f.image_path = project / "frames" / (f.name + ".png");
    f.cam_from_world = sc::LookAt(Eigen::Vector3d(3.0 * std::cos(angle), 3.0 * std::sin(angle),
                                                  height),
                                  Eigen::Vector3d::Zero());
    Image image(size, size, 3);
    for (int row = 0; row < size; ++row) {
      for (int col = 0; col < size; ++col) {
        const Ray ray = PixelRay(dataset.cameras[0], f.cam_from_world, col + 0.5, row + 0.5);
        const Eigen::Vector3d c = sc::CastRay(spheres, ray, Eigen::Vector3d::Ones());
        for (int k = 0; k < 3; ++k) image.at(col, row, k) = static_cast<float>(c[k]);
      }
    }
    SaveImage(f.image_path, image);
    dataset.frames.push_back(f);
  }
  WriteTransformsJson(dataset, project / "poses" / "transforms.json");
  Json preset = train::LoadPreset("fast");
  preset["occupancy"]["warmup_updates"] = 2;
  preset["sampling"]["step_size"] = 0.02;
  preset["training"]["occupancy_update_interval"] = 8;
  preset["training"]["occupancy_warmup_interval"] = 4;
  preset["training"]["mse_warmup_steps"] = 50;
  preset["training"]["eval_interval"] = 0;
  const fs::path preset_path = project / "quick.json";
  WriteJsonFile(preset_path, preset);
  return preset_path;
}

}  // namespace plantnerf::ui::testing
