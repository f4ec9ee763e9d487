// Tiny fake plant projects for the protocol, report and `plantnerf eval` tests: residual files
// with a known score distribution written through core/conformal/residual_file.h, a
// train_summary.json and a manifest. Header-only so core and CLI tests share it.
#pragma once

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "core/conformal/residual_file.h"
#include "core/util/json.h"
#include "core/util/rng.h"

namespace plantnerf::testing {

// How a fake plant's rays are drawn: U_total per ray ~ Uniform(u_min, u_max), split half U_al
// and half U_ep, and the true colour = predicted + error_scale·sqrt(U_total)·z with z ~ N(0, I₃).
// Then every ray's conformal score ‖ĉ − c‖/sqrt(U_total + ε) is ≈ error_scale·χ₃ — the same
// distribution in every plant, i.e. exchangeable across plants.
struct FakePlantSpec {
  std::string name;
  int rays = 2000;
  double u_min = 1e-4, u_max = 1e-3;
  double error_scale = 2.0;
  uint64_t seed = 1;
  double psnr = 28.0;  // written into model/train_summary.json
  std::vector<uint8_t> regions;  // region label per ray, cycled (empty: a version 1 file)
};

// Writes `<bench>/<name>/maps/residuals.bin` and `<bench>/<name>/model/train_summary.json`.
inline void WriteFakePlant(const std::filesystem::path& bench, const FakePlantSpec& spec) {
  Rng rng(spec.seed);
  std::vector<float> pred, truth, u_al, u_ep;
  for (int i = 0; i < spec.rays; ++i) {
    const double u = spec.u_min + (spec.u_max - spec.u_min) * rng.UniformDouble();
    for (int c = 0; c < 3; ++c) {
      pred.push_back(0.5f);
      truth.push_back(static_cast<float>(0.5 + spec.error_scale * std::sqrt(u) * rng.Normal()));
    }
    u_al.push_back(static_cast<float>(0.5 * u));
    u_ep.push_back(static_cast<float>(0.5 * u));
  }
  std::vector<uint8_t> regions;
  for (int i = 0; i < spec.rays && !spec.regions.empty(); ++i) {
    regions.push_back(spec.regions[i % spec.regions.size()]);
  }
  const std::filesystem::path dir = bench / spec.name;
  conformal::WriteResidualFile(conformal::ResidualFilePath(dir), pred, truth, u_al, u_ep, regions);
  WriteJsonFile(dir / "model" / "train_summary.json",
                {{"heldout_psnr", spec.psnr}, {"seconds", 100.0}, {"iterations", 1000},
                 {"preset", "fast"}});
}

// Writes `n` fake plants p00 … and a manifest; plants alternate n_frames 15 / 30 and the roles
// calibration / test, and plants 2b and 2b + 1 share base_plant "b<b>" (the same plant in the two
// configurations n_frames = 15 and 30).
inline void WriteFakeBenchmark(const std::filesystem::path& bench, int n, int rays = 2000) {
  Json plants = Json::array();
  for (int i = 0; i < n; ++i) {
    FakePlantSpec spec;
    spec.name = (i < 10 ? "p0" : "p") + std::to_string(i);
    spec.rays = rays;
    spec.seed = 1000 + i;
    spec.psnr = (i % 2 == 0 ? 26.0 : 29.0) + 0.1 * i;
    WriteFakePlant(bench, spec);
    plants.push_back({{"name", spec.name},
                      {"role", i % 2 == 0 ? "calibration" : "test"},
                      {"n_frames", i % 2 == 0 ? 15 : 30},
                      {"base_plant", "b" + std::to_string(i / 2)}});
  }
  WriteJsonFile(bench / "manifest.json",
                {{"name", "fake"}, {"defaults", {{"preset", "fast"}}}, {"plants", plants}});
}

// A real project `dir`: residuals of `views` held-out views of 20×20 (errors `scale`·sqrt(U)·z)
// listed in maps/uncertainty.json (plus one training view), PSNR 28 dB.
inline void WriteFakeRealProject(const std::filesystem::path& dir, double scale, int views = 4) {
  FakePlantSpec spec;
  spec.name = dir.filename().string();
  spec.rays = 400 * views;
  spec.error_scale = scale;
  spec.seed = 4242;
  WriteFakePlant(dir.parent_path(), spec);
  Json v = Json::array();
  for (int i = 0; i < views; ++i) {
    v.push_back({{"view", 8 * i}, {"heldout", true}, {"width", 20}, {"height", 20},
                 {"stem", "v" + std::to_string(i)}, {"name", "x.png"}});
  }
  v.push_back({{"view", 1}, {"heldout", false}, {"width", 20}, {"height", 20}});
  WriteJsonFile(dir / "maps" / "uncertainty.json", {{"views", v}});
}

}  // namespace plantnerf::testing
