// A tiny fake plant project for the UI tests: maps of two views (one held-out with ground truth)
// written as float TIFFs with distinct, known patterns, an uncertainty.json, and optionally a
// calibration store of `n_scores` scores.
#pragma once

#include <cmath>
#include <filesystem>
#include <string>

#include "core/conformal/calibration_store.h"
#include "core/io/image.h"
#include "core/util/file.h"
#include "core/util/json.h"

namespace plantnerf::ui::testing {

inline constexpr int kFakeWidth = 40;
inline constexpr int kFakeHeight = 30;

// Writes <project>/maps/{000_a,001_b}_{rgb,u_al,u_ep,u_total,depth}.tiff (+ 001_b_gt.tiff) and,
// when n_scores > 0, <project>/calibration with scores 0.1, 0.2, … (n_scores of them). With
// !gt_in_maps the ground truth of the held-out view is instead the dataset image images/b.png of
// <project>/transforms.json (frame name "b.png" in uncertainty.json), as in a real project.
inline void WriteFakeProject(const std::filesystem::path& project, int n_scores,
                             bool gt_in_maps = true) {
  namespace fs = std::filesystem;
  const fs::path maps = project / "maps";
  fs::create_directories(maps);
  for (int v = 0; v < 2; ++v) {
    const std::string stem = v == 0 ? "000_a" : "001_b";
    Image rgb(kFakeWidth, kFakeHeight, 3), gt(kFakeWidth, kFakeHeight, 3);
    Image u_al(kFakeWidth, kFakeHeight, 1), u_ep(kFakeWidth, kFakeHeight, 1);
    Image u_total(kFakeWidth, kFakeHeight, 1), depth(kFakeWidth, kFakeHeight, 1);
    for (int y = 0; y < kFakeHeight; ++y) {
      for (int x = 0; x < kFakeWidth; ++x) {
        const float fx = x / float(kFakeWidth - 1), fy = y / float(kFakeHeight - 1);
        rgb.at(x, y, 0) = 0.2f + 0.6f * fx;
        rgb.at(x, y, 1) = 0.7f;
        rgb.at(x, y, 2) = 0.3f * fy;
        for (int c = 0; c < 3; ++c) {
          gt.at(x, y, c) = rgb.at(x, y, c) + 0.05f * std::sin(0.7f * x + 1.3f * y + c);
        }
        u_al.at(x, y, 0) = 0.01f * fx;           // left → right
        u_ep.at(x, y, 0) = 0.01f * (1.0f - fy);  // top → bottom, reversed
        u_total.at(x, y, 0) = u_al.at(x, y, 0) + u_ep.at(x, y, 0);
        depth.at(x, y, 0) = 1.0f + fx * fy;
      }
    }
    SaveImage(maps / (stem + "_rgb.tiff"), rgb);
    SaveImage(maps / (stem + "_u_al.tiff"), u_al);
    SaveImage(maps / (stem + "_u_ep.tiff"), u_ep);
    SaveImage(maps / (stem + "_u_total.tiff"), u_total);
    SaveImage(maps / (stem + "_depth.tiff"), depth);
    if (v == 1 && gt_in_maps) SaveImage(maps / (stem + "_gt.tiff"), gt);
    if (v == 1 && !gt_in_maps) {
      fs::create_directories(project / "images");
      SaveImage(project / "images" / "b.png", gt);
      WriteJsonFile(project / "transforms.json",
                    Json{{"frames", Json::array({Json{{"file_path", "images/b.png"}}})}});
    }
  }
  WriteJsonFile(
      maps / "uncertainty.json",
      Json{
          {"views", Json::array({Json{{"stem", "000_a"}, {"heldout", false}},
                                 Json{{"stem", "001_b"}, {"heldout", true}, {"name", "b.png"}}})}});
  if (n_scores > 0) {
    conformal::CalibrationStore store;
    for (int i = 0; i < n_scores; ++i) {
      store.sorted_scores.push_back(0.1f * (i + 1));
      store.plant_of_score.push_back(0);
    }
    store.metadata.plants = {"cal_plant"};
    store.metadata.rays_per_plant = {n_scores};
    store.metadata.n = n_scores;
    conformal::SaveCalibrationStore(store, project / "calibration");
  }
}

}  // namespace plantnerf::ui::testing
