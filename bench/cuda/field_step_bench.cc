// Speed of the fast field's training step on the GPU (docs/cuda.md), everything on the device:
// field forward (hash grid, fused MLPs, heads) → compositing forward → compositing backward of a
// fixed colour gradient → field backward (fused MLPs, cuBLAS weight gradients, hash-table atomics)
// → Adam (lazy over touched table rows, dense over the MLPs) → zero-grad. Rays of a fixed number
// of samples along random lines through the unit box (no occupancy marching: the samples are
// given). Prints samples/s of the median step, and one line of JSON with --json.
//
//   bench_cuda_field_step [--preset fast] [--rays 4096] [--samples-per-ray 64] [--reps 20] [--json]
#include <cuda_runtime.h>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "core/field/cuda/cuda_field.h"
#include "core/field/cuda/kernels.h"
#include "core/field/dual_head_field.h"
#include "core/field/field_backend.h"
#include "core/train/presets.h"
#include "core/util/check.h"
#include "core/util/rng.h"

namespace plantnerf {
namespace {

using Clock = std::chrono::steady_clock;

template <typename T>
T* Upload(const std::vector<T>& host) {
  T* p = nullptr;
  THROW_CHECK(cudaMalloc(reinterpret_cast<void**>(&p), std::max<size_t>(1, host.size()) * sizeof(T)) ==
              cudaSuccess);
  THROW_CHECK(cudaMemcpy(p, host.data(), host.size() * sizeof(T), cudaMemcpyHostToDevice) ==
              cudaSuccess);
  return p;
}

int Run(const std::string& preset, int rays, int per_ray, int reps, bool json) {
  std::string description;
  if (!CudaDeviceAvailable(&description)) throw UserError("bench_cuda_field_step", description);
  const Json config = JsonGet<Json>(train::LoadPreset(preset), "field", preset, "a field section");
  auto field = std::make_unique<cuda::CudaHashGridField>(
      std::make_unique<DualHeadField>(DualHeadConfig::FromJson(config), 1));
  field->SetFrequencyAnnealing(1.0f);
  const int64_t n = int64_t{rays} * per_ray;
  Rng rng(1, 2);
  std::vector<float> pos(3 * n), dir(3 * n), dt(n, 1.0f / per_ray), d_color(3 * rays);
  std::vector<int64_t> offsets(rays + 1);
  for (int r = 0; r < rays; ++r) {
    offsets[r] = int64_t{r} * per_ray;
    float o[3], d[3];
    double norm2 = 0;
    for (int a = 0; a < 3; ++a) {
      o[a] = rng.Uniform();
      d[a] = static_cast<float>(rng.Uniform(-1.0, 1.0));
      norm2 += double(d[a]) * d[a];
    }
    for (int a = 0; a < 3; ++a) d[a] = static_cast<float>(d[a] / std::sqrt(norm2));
    for (int k = 0; k < per_ray; ++k) {
      const int64_t s = int64_t{r} * per_ray + k;
      for (int a = 0; a < 3; ++a) {
        pos[3 * s + a] = o[a] + (static_cast<float>(k) / per_ray - 0.5f) * d[a];
        dir[3 * s + a] = d[a];
      }
    }
    for (int c = 0; c < 3; ++c) d_color[3 * r + c] = static_cast<float>(rng.Uniform(-1.0, 1.0) / rays);
  }
  offsets[rays] = n;
  const std::vector<float> background = {1.0f, 1.0f, 1.0f};
  float* d_pos = Upload(pos);
  float* d_dir = Upload(dir);
  float* d_dt = Upload(dt);
  float* d_dcolor = Upload(d_color);
  float* d_bg = Upload(background);
  int64_t* d_off = Upload(offsets);
  std::vector<float> zeros(3 * n, 0.0f);
  float* sigma = Upload(std::vector<float>(n));
  float* rgb = Upload(zeros);
  float* weights = Upload(std::vector<float>(n));
  float* color = Upload(std::vector<float>(3 * rays));
  float* opacity = Upload(std::vector<float>(rays));
  float* g_sigma = Upload(std::vector<float>(n));
  float* g_rgb = Upload(zeros);
  cuda::DeviceAdamOptions adam;
  adam.weight_decay = 1e-6;

  auto step = [&](int64_t i) {
    field->ZeroGrad();
    field->ForwardDevice(d_pos, d_dir, n, DropoutMode::PerSample(static_cast<uint64_t>(i)), sigma,
                         rgb, nullptr);
    cuda::LaunchCompositeForward(d_off, rays, sigma, rgb, d_dt, d_bg, color, opacity, weights);
    cuda::LaunchCompositeBackward(d_off, rays, sigma, rgb, d_dt, d_bg, opacity, weights, d_dcolor,
                                  g_sigma, g_rgb);
    field->BackwardDevice(g_sigma, g_rgb, nullptr);
    field->AdamStepDevice(adam, 1e-2);
  };
  for (int i = 0; i < 3; ++i) step(i);  // warm-up (allocations, cuBLAS heuristics)
  field->Synchronize();
  std::vector<double> ms;
  for (int i = 0; i < reps; ++i) {
    const auto t = Clock::now();
    step(100 + i);
    field->Synchronize();
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t).count());
  }
  std::sort(ms.begin(), ms.end());
  const double median = ms[ms.size() / 2];
  const double samples_per_s = static_cast<double>(n) / (median * 1e-3);
  std::vector<float> check(n);
  THROW_CHECK(cudaMemcpy(check.data(), sigma, n * 4, cudaMemcpyDeviceToHost) == cudaSuccess);
  const bool finite = std::all_of(check.begin(), check.end(), [](float v) { return std::isfinite(v); });
  if (json) {
    std::printf("%s\n", Json{{"bench", "cuda_field_step"}, {"device", description},
                             {"preset", preset}, {"rays", rays}, {"samples_per_ray", per_ray},
                             {"samples", n}, {"median_ms", median}, {"min_ms", ms.front()},
                             {"samples_per_s", samples_per_s}, {"finite", finite}}
                            .dump()
                            .c_str());
  } else {
    std::printf("CUDA %s step on %s: %lld samples (%d rays x %d), median %.3f ms (min %.3f) over "
                "%d steps: %.2f M samples/s%s\n",
                preset.c_str(), description.c_str(), static_cast<long long>(n), rays, per_ray,
                median, ms.front(), reps, samples_per_s * 1e-6, finite ? "" : "  (NON-FINITE σ!)");
  }
  for (void* p : {static_cast<void*>(d_pos), static_cast<void*>(d_dir), static_cast<void*>(d_dt),
                  static_cast<void*>(d_dcolor), static_cast<void*>(d_bg), static_cast<void*>(d_off),
                  static_cast<void*>(sigma), static_cast<void*>(rgb), static_cast<void*>(weights),
                  static_cast<void*>(color), static_cast<void*>(opacity),
                  static_cast<void*>(g_sigma), static_cast<void*>(g_rgb)})
    cudaFree(p);
  return finite ? 0 : 1;
}

}  // namespace
}  // namespace plantnerf

int main(int argc, char** argv) {
  CLI::App app{"GPU training-step throughput of the hash-grid field"};
  std::string preset = "fast";
  int rays = 4096, per_ray = 64, reps = 20;
  bool json = false;
  app.add_option("--preset", preset, "Preset whose field is used");
  app.add_option("--rays", rays, "Rays per step")->check(CLI::Range(1, 1 << 20));
  app.add_option("--samples-per-ray", per_ray, "Samples per ray")->check(CLI::Range(1, 1024));
  app.add_option("--reps", reps, "Timed steps")->check(CLI::Range(1, 10000));
  app.add_flag("--json", json, "One line of JSON");
  CLI11_PARSE(app, argc, argv);
  try {
    return plantnerf::Run(preset, rays, per_ray, reps, json);
  } catch (const plantnerf::UserError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
