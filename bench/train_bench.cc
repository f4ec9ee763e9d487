// Training throughput on this machine, side by side in one run (issue #5, acceptance 3):
//  1. the float GEMM peak (Eigen, 1 and 2 threads): the ceiling for MLP work;
//  2. one field step — forward + backward + Adam + zero-grad — on a fixed batch of random
//     samples, for the `fast` field (hash grid, 2^16 samples) and the `paper` field (8×256 MLP,
//     4096 samples, the batch bench/pytorch_mlp.py uses);
//  3. whole training steps (sampling, field, compositing, losses, Adam, occupancy) of the
//     `fast` and `paper` presets on a small analytic scene.
// Usage: bench_train [--quick] [--json]. bench/run_train_bench.sh adds the PyTorch numbers.
#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstring>
#include <iostream>
#include <vector>

#include <fmt/format.h>

#include "core/field/field.h"
#include "core/train/adam.h"
#include "core/train/presets.h"
#include "core/train/trainer.h"
#include "core/util/json.h"
#include "core/util/logging.h"
#include "core/util/rng.h"
#include "core/util/threads.h"
#include "tests/core/train/synthetic_scene.h"

namespace plantnerf {
namespace {

using Clock = std::chrono::steady_clock;
using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Process CPU time (all threads) in seconds: on a shared machine wall time overstates the cost,
// CPU time / threads is what the cores deliver when they are ours.
double CpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// GFLOP/s of C = A·B for A m×k, B k×n, rows split over `threads`.
double GemmGflops(int m, int k, int n, int threads, int reps) {
  RowMatrix a = RowMatrix::Random(m, k), b = RowMatrix::Random(k, n), c(m, n);
  ThreadPool pool(threads);
  std::vector<double> times;
  for (int r = 0; r < reps + 1; ++r) {
    const auto t0 = Clock::now();
    pool.ParallelFor(0, m, [&](int64_t begin, int64_t end, int) {
      c.middleRows(begin, end - begin).noalias() = a.middleRows(begin, end - begin) * b;
    });
    if (r > 0) times.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
  }
  return 2.0 * m * k * n / Median(times) * 1e-9;
}

struct FieldStepResult {
  double samples_per_second = 0;      // wall
  double ms_per_step = 0;             // wall
  double cpu_samples_per_second = 0;  // n / (CPU time / threads)
};

// Forward (per-sample dropout) + backward (random upstream gradients) + Adam + ZeroGrad.
FieldStepResult FieldStep(const Json& field_config, int64_t n, int threads, int reps) {
  ThreadPool pool(threads);
  auto field = MakeField(field_config, 1);
  field->SetThreadPool(&pool);
  auto ws = field->MakeWorkspace();
  Rng rng(7);
  std::vector<float> x(3 * n), d(3 * n), g_sigma(n), g_rgb(3 * n), g_beta(n);
  for (auto& v : x) v = rng.Uniform();
  for (int64_t i = 0; i < n; ++i) {
    Eigen::Vector3f dir(rng.Normal(), rng.Normal(), rng.Normal());
    dir.normalize();
    for (int k = 0; k < 3; ++k) d[3 * i + k] = dir[k];
  }
  for (auto& v : g_sigma) v = 1e-3f * static_cast<float>(rng.Normal());
  for (auto& v : g_rgb) v = 1e-3f * static_cast<float>(rng.Normal());
  for (auto& v : g_beta) v = 1e-3f * static_cast<float>(rng.Normal());
  train::Adam adam({});
  FieldOutput out;
  std::vector<double> times, cpu_times;
  for (int r = 0; r < reps + 1; ++r) {
    const auto t0 = Clock::now();
    const double c0 = CpuSeconds();
    field->Forward(x.data(), d.data(), n, DropoutMode::PerSample(r), &out, ws.get());
    field->Backward(g_sigma.data(), g_rgb.data(), g_beta.data(), ws.get());
    adam.Step(train::MakeParamViews(field->Parameters()), 1e-3, &pool);
    field->ZeroGrad();
    if (r > 0) {
      times.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
      cpu_times.push_back((CpuSeconds() - c0) / threads);
    }
  }
  const double t = Median(times);
  return {n / t, 1e3 * t, n / Median(cpu_times)};
}

// Whole training steps of a preset on the analytic sphere scene.
train::TrainSummary TrainerSteps(const std::string& preset_name, int iterations, int batch,
                                 int threads, int image_size, double* cpu_seconds) {
  const model::TrainingData data = model::TrainingData::FromImages(
      train::scene::MakeSphereViews(16, image_size), train::scene::SphereBounds(), {});
  Json preset = train::LoadPreset(preset_name);
  const Json overrides = {{"iterations", iterations}, {"batch_rays", batch}, {"threads", threads},
                          {"eval_interval", 0}, {"early_stop", false}};
  train::Trainer trainer(train::ResolveRunConfig(preset, overrides, data), &data);
  const double c0 = CpuSeconds();
  train::TrainSummary s = trainer.Run();
  *cpu_seconds = CpuSeconds() - c0;
  return s;
}

}  // namespace
}  // namespace plantnerf

int main(int argc, char** argv) {
  using namespace plantnerf;
  bool quick = false, json = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--quick")) quick = true;
    if (!std::strcmp(argv[i], "--json")) json = true;
  }
  SetMinLogLevel(LogLevel::kWarning);
  const int reps = quick ? 3 : 7;
  Json report;
  for (int threads : {1, 2}) {
    const std::string t = std::to_string(threads);
    report["gemm_gflops_4096x64x64_t" + t] = GemmGflops(4096, 64, 64, threads, reps * 3);
    report["gemm_gflops_4096x256x256_t" + t] = GemmGflops(4096, 256, 256, threads, reps);
    Json fast_field = train::LoadPreset("fast")["field"];
    fast_field["encoding"]["log2_hashmap_size"] = 19;
    fast_field["encoding"]["max_resolution"] = 1024;
    const auto fast = FieldStep(fast_field, 1 << 16, threads, reps);
    report["fast_field_step_samples_per_s_t" + t] = fast.samples_per_second;
    report["fast_field_step_ms_t" + t] = fast.ms_per_step;
    report["fast_field_step_cpu_samples_per_s_t" + t] = fast.cpu_samples_per_second;
    const auto paper = FieldStep(train::LoadPreset("paper")["field"], 4096, threads, reps);
    report["paper_field_step_samples_per_s_t" + t] = paper.samples_per_second;
    report["paper_field_step_ms_t" + t] = paper.ms_per_step;
    report["paper_field_step_cpu_samples_per_s_t" + t] = paper.cpu_samples_per_second;
  }
  double fast_cpu = 0, paper_cpu = 0;
  const auto fast_run = TrainerSteps("fast", quick ? 100 : 400, 4096, 2, 128, &fast_cpu);
  report["fast_trainer_samples_per_s_t2"] = fast_run.samples_per_second;
  // Includes the final evaluation renders, so a slight underestimate.
  report["fast_trainer_cpu_samples_per_s_t2"] =
      fast_run.samples_per_second * fast_run.seconds / (fast_cpu / 2.0);
  report["fast_trainer_samples_per_ray"] =
      fast_run.samples_per_second / (fast_run.iterations_per_second * 4096);
  report["fast_trainer_it_per_s_t2"] = fast_run.iterations_per_second;
  const auto paper_run = TrainerSteps("paper", quick ? 2 : 4, 1024, 2, 64, &paper_cpu);
  report["paper_trainer_samples_per_s_t2"] = paper_run.samples_per_second;
  report["paper_trainer_cpu_samples_per_s_t2"] =
      paper_run.samples_per_second * paper_run.seconds / (paper_cpu / 2.0);
  report["paper_trainer_it_per_s_t2"] = paper_run.iterations_per_second;
  if (json) {
    std::cout << report.dump(2) << std::endl;
    return 0;
  }
  for (int threads : {1, 2}) {
    const std::string t = std::to_string(threads);
    std::cout << fmt::format(
        "threads {}: GEMM 4096x64x64 {:.1f} GFLOP/s, 4096x256x256 {:.1f} GFLOP/s | fast field step "
        "(2^16 samples) {:.3f} M samples/s ({:.1f} ms) | paper field step (4096) {:.0f} samples/s "
        "({:.1f} ms)\n",
        threads, report["gemm_gflops_4096x64x64_t" + t].get<double>(),
        report["gemm_gflops_4096x256x256_t" + t].get<double>(),
        report["fast_field_step_samples_per_s_t" + t].get<double>() * 1e-6,
        report["fast_field_step_ms_t" + t].get<double>(),
        report["paper_field_step_samples_per_s_t" + t].get<double>(),
        report["paper_field_step_ms_t" + t].get<double>());
  }
  std::cout << fmt::format(
      "whole training steps, 2 threads: fast {:.3f} M samples/s ({:.1f} it/s, 4096 rays, 128x128 "
      "views) | paper {:.0f} samples/s ({:.2f} it/s, 1024 rays)\n",
      report["fast_trainer_samples_per_s_t2"].get<double>() * 1e-6,
      report["fast_trainer_it_per_s_t2"].get<double>(),
      report["paper_trainer_samples_per_s_t2"].get<double>(),
      report["paper_trainer_it_per_s_t2"].get<double>());
  return 0;
}
