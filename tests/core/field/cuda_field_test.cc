// The CUDA field against the CPU field (core/field/cuda/cuda_field.h): forward and backward on a
// fixed batch with fixed masks to 1e-4 relative, the device Adam against the CPU Adam's update,
// and the compositing kernels against core/volume. Every test skips, with the reason, when no
// usable CUDA device is present (CI builds with nvcc but has no GPU).
#include <gtest/gtest.h>

#include <cuda_runtime.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "core/field/cuda/cuda_field.h"
#include "core/field/cuda/kernels.h"
#include "core/field/dual_head_field.h"
#include "core/field/field_backend.h"
#include "core/field/field_reference.h"
#include "core/util/rng.h"
#include "core/volume/compositing.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {

constexpr double kTolerance = 1e-4;

#define SKIP_WITHOUT_GPU()                                      \
  do {                                                          \
    std::string why_;                                           \
    if (!CudaDeviceAvailable(&why_)) GTEST_SKIP() << why_;      \
  } while (0)

// The fast preset's field (resources/presets/fast.json) with a smaller table.
Json FastConfig(int hidden_layers) {
  return Json{{"otype", "HashGridField"},
              {"encoding",
               {{"n_levels", 16},
                {"n_features_per_level", 2},
                {"log2_hashmap_size", 15},
                {"base_resolution", 16},
                {"max_resolution", 1024},
                {"init_scale", 0.3}}},
              {"trunk", {{"n_neurons", 64}, {"n_hidden_layers", hidden_layers}}},
              {"color_mlp", {{"n_neurons", 64}, {"n_hidden_layers", 2}}},
              {"dropout", 0.1}};
}

std::unique_ptr<cuda::CudaHashGridField> MakeCuda(const Json& config, uint64_t seed) {
  return std::make_unique<cuda::CudaHashGridField>(
      std::make_unique<DualHeadField>(DualHeadConfig::FromJson(config), seed));
}

void ExpectMatchesCpu(const Json& config, int64_t n) {
  FieldReference cpu = MakeFieldReferenceInputs(config, 5, n);
  FieldReference gpu = cpu;
  DualHeadField cpu_field(DualHeadConfig::FromJson(config), cpu.seed);
  RunFieldReference(cpu_field, &cpu);
  auto gpu_field = MakeCuda(config, gpu.seed);
  RunFieldReference(*gpu_field, &gpu);
  for (const auto& d : CompareFieldReferences(cpu, gpu)) {
    EXPECT_LE(d.relative, kTolerance) << d.name << ": max |diff| " << d.max_abs_diff
                                      << " of max |ref| " << d.max_abs_ref;
  }
}

TEST(CudaField, FastFieldMatchesCpu) {
  SKIP_WITHOUT_GPU();
  ExpectMatchesCpu(FastConfig(1), 8192);
}

TEST(CudaField, BalancedFieldMatchesCpu) {
  SKIP_WITHOUT_GPU();
  ExpectMatchesCpu(FastConfig(2), 4096);
}

TEST(CudaField, PlacedByTheBackend) {
  SKIP_WITHOUT_GPU();
  auto placed = PlaceField(std::make_unique<DualHeadField>(
                               DualHeadConfig::FromJson(FastConfig(1)), 2), FieldDevice::kCuda);
  EXPECT_EQ(DeviceOf(*placed), FieldDevice::kCuda);
  // The paper field has no CUDA kernels: it stays on the CPU.
  auto paper = PlaceField(std::make_unique<DualHeadField>(
                              DualHeadConfig::Defaults("NerfMlpField"), 2), FieldDevice::kCuda);
  EXPECT_EQ(DeviceOf(*paper), FieldDevice::kCpu);
}

TEST(CudaField, DeviceAdamMatchesTheHostUpdate) {
  SKIP_WITHOUT_GPU();
  const Json config = FastConfig(1);
  FieldReference ref = MakeFieldReferenceInputs(config, 9, 4096);
  auto gpu = MakeCuda(config, 9);
  RunFieldReference(*gpu, &ref);  // leaves gradients cleared; redo one train pass
  const int64_t n = ref.NumSamples();
  auto ws = gpu->MakeWorkspace();
  FieldOutput out;
  gpu->ZeroGrad();
  gpu->Forward(ref.arrays["positions"].data(), ref.arrays["directions"].data(), n,
               DropoutMode::PerSample(3), &out, ws.get());
  gpu->Backward(ref.arrays["d_sigma"].data(), ref.arrays["d_rgb"].data(),
                ref.arrays["d_beta"].data(), ws.get());
  // Host copy of the expected update: Adam's first step moves every touched value by
  // -lr·g/(|g| + ε) (m̂ = g, v̂ = g²), i.e. by -lr·sign(g) where g ≠ 0.
  std::vector<std::vector<float>> before, grads;
  std::vector<std::vector<uint32_t>> rows;
  for (ParameterBlock* b : gpu->Parameters()) {
    before.push_back(b->values);
    grads.push_back(b->grads);
    rows.push_back(b->touched_rows);
  }
  const double lr = 1e-2;
  gpu->AdamStepDevice(cuda::DeviceAdamOptions{}, lr);
  gpu->DownloadParameters();
  const auto blocks = gpu->Parameters();
  for (size_t b = 0; b < blocks.size(); ++b) {
    const ParameterBlock& block = *blocks[b];
    std::vector<char> updated(block.values.size(), !block.sparse);
    for (uint32_t r : rows[b])
      for (int f = 0; f < block.row_size; ++f) updated[size_t{r} * block.row_size + f] = 1;
    for (size_t i = 0; i < block.values.size(); ++i) {
      const float g = grads[b][i];
      const double expected =
          updated[i] && g != 0.0f ? before[b][i] - lr * (g > 0 ? 1.0 : -1.0) : before[b][i];
      ASSERT_NEAR(block.values[i], expected, 1e-6 + 1e-5 * std::abs(expected))
          << block.name << " element " << i;
    }
  }
}

TEST(CudaField, CompositingMatchesCpu) {
  SKIP_WITHOUT_GPU();
  Rng rng(testing::kTestSeed, 1);
  const int64_t rays = 300;
  std::vector<int64_t> offsets(rays + 1, 0);
  for (int64_t r = 0; r < rays; ++r) offsets[r + 1] = offsets[r] + rng.UniformInt(40);
  const int64_t n = offsets[rays];
  std::vector<float> sigma(n), rgb(3 * n), t0(n), t1(n), dt(n), d_color(3 * rays);
  for (int64_t r = 0; r < rays; ++r) {
    float t = 0.0f;
    for (int64_t i = offsets[r]; i < offsets[r + 1]; ++i) {
      sigma[i] = static_cast<float>(rng.Uniform(0.0, 30.0));
      for (int k = 0; k < 3; ++k) rgb[3 * i + k] = rng.Uniform();
      t0[i] = t;
      t += static_cast<float>(rng.Uniform(0.001, 0.02));
      t1[i] = t;
      dt[i] = t1[i] - t0[i];
    }
  }
  for (float& g : d_color) g = static_cast<float>(rng.Uniform(-1.0, 1.0));
  CompositeInput in;
  in.offsets = offsets.data();
  in.n_rays = rays;
  in.sigma = sigma.data();
  in.rgb = rgb.data();
  in.t_start = t0.data();
  in.t_end = t1.data();
  in.background[0] = 1.0f, in.background[1] = 0.5f, in.background[2] = 0.25f;
  RayOutput fwd;
  CompositeForward(in, &fwd);
  CompositeGrad grad;
  grad.d_rgb = d_color.data();
  SampleGrad back;
  CompositeBackward(in, fwd, grad, &back);

  auto up = [](const void* src, size_t bytes) {
    void* p = nullptr;
    EXPECT_EQ(cudaMalloc(&p, bytes), cudaSuccess);
    EXPECT_EQ(cudaMemcpy(p, src, bytes, cudaMemcpyHostToDevice), cudaSuccess);
    return p;
  };
  auto* d_off = static_cast<int64_t*>(up(offsets.data(), offsets.size() * 8));
  auto* d_sigma = static_cast<float*>(up(sigma.data(), n * 4));
  auto* d_rgb = static_cast<float*>(up(rgb.data(), 3 * n * 4));
  auto* d_dt = static_cast<float*>(up(dt.data(), n * 4));
  auto* d_bg = static_cast<float*>(up(in.background, 12));
  auto* d_dcolor = static_cast<float*>(up(d_color.data(), 3 * rays * 4));
  std::vector<float> zeros(3 * std::max(n, rays), 0.0f);
  auto* color = static_cast<float*>(up(zeros.data(), 3 * rays * 4));
  auto* opacity = static_cast<float*>(up(zeros.data(), rays * 4));
  auto* weights = static_cast<float*>(up(zeros.data(), n * 4));
  auto* g_sigma = static_cast<float*>(up(zeros.data(), n * 4));
  auto* g_rgb = static_cast<float*>(up(zeros.data(), 3 * n * 4));
  cuda::LaunchCompositeForward(d_off, rays, d_sigma, d_rgb, d_dt, d_bg, color, opacity, weights);
  cuda::LaunchCompositeBackward(d_off, rays, d_sigma, d_rgb, d_dt, d_bg, opacity, weights,
                                d_dcolor, g_sigma, g_rgb);
  auto down = [](const float* src, size_t count) {
    std::vector<float> v(count);
    EXPECT_EQ(cudaMemcpy(v.data(), src, count * 4, cudaMemcpyDeviceToHost), cudaSuccess);
    return v;
  };
  auto near = [](const std::vector<float>& a, const std::vector<float>& b, const char* what) {
    ASSERT_EQ(a.size(), b.size());
    double scale = 0, diff = 0;
    for (size_t i = 0; i < a.size(); ++i) {
      scale = std::max(scale, std::abs(double(b[i])));
      diff = std::max(diff, std::abs(double(a[i]) - b[i]));
    }
    EXPECT_LE(diff, kTolerance * std::max(scale, 1e-30)) << what;
  };
  near(down(color, 3 * rays), fwd.rgb, "colour");
  near(down(opacity, rays), fwd.opacity, "opacity");
  near(down(weights, n), fwd.weights, "weights");
  near(down(g_sigma, n), back.d_sigma, "d_sigma");
  near(down(g_rgb, 3 * n), back.d_rgb, "d_rgb");
  for (void* p : {static_cast<void*>(d_off), static_cast<void*>(d_sigma),
                  static_cast<void*>(d_rgb), static_cast<void*>(d_dt), static_cast<void*>(d_bg),
                  static_cast<void*>(d_dcolor), static_cast<void*>(color),
                  static_cast<void*>(opacity), static_cast<void*>(weights),
                  static_cast<void*>(g_sigma), static_cast<void*>(g_rgb)})
    cudaFree(p);
}

}  // namespace
}  // namespace plantnerf
