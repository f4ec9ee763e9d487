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
  const std::filesystem::path dir = bench / spec.name;
  conformal::WriteResidualFile(conformal::ResidualFilePath(dir), pred, truth, u_al, u_ep);
  WriteJsonFile(dir / "model" / "train_summary.json",
                {{"heldout_psnr", spec.psnr}, {"seconds", 100.0}, {"iterations", 1000},
                 {"preset", "fast"}});
}

// Writes `n` fake plants p00 … and a manifest; plants alternate n_frames 15 / 30 and the roles
// calibration / test.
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
                      {"n_frames", i % 2 == 0 ? 15 : 30}});
  }
  WriteJsonFile(bench / "manifest.json",
                {{"name", "fake"}, {"defaults", {{"preset", "fast"}}}, {"plants", plants}});
}

}  // namespace plantnerf::testing
