// Field kernel benchmark (issue #5, acceptance 3): per-kernel wall time of one training step of
// the fast field on a batch of ~2^16 samples, samples/s, the paper field's throughput, and the
// machine's float GEMM rate measured with Eigen in the same run.
//
//   bench_field [--threads N] [--reps R] [--samples S] [--paper-samples P] [--log2-table T]
//
// The step: march rays through an occupancy grid → field forward (encoding, MLPs) → compositing
// forward/backward → field backward (MLPs, encoding) → core/train's Adam (lazy over the touched
// hash rows, dense over the MLPs; the fast preset's β2 0.99, ε 1e-15, weight decay 1e-6) → zero-grad.
// Figures are medians over R repetitions after one warm-up.
#include <Eigen/Core>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <functional>
#include <string>
#include <vector>

#include "core/field/dual_head_field.h"
#include "core/field/huge_pages.h"
#include "core/field/occupancy_grid.h"
#include "core/train/adam.h"
#include "core/util/rng.h"
#include "core/util/threads.h"
#include "core/volume/compositing.h"
#include "core/volume/sampling.h"

namespace plantnerf {
namespace {

using Clock = std::chrono::steady_clock;
double MsSince(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}
double CpuMs() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}
double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

// Eigen float GEMM (m×k · k×n) GFLOP/s on `threads` threads, each running its own product.
double GemmGflops(int threads, ThreadPool* pool) {
  const int m = 4096, k = 64, n = 64, reps = 40;
  using Mat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  std::vector<Mat> a(threads, Mat::Random(m, k)), b(threads, Mat::Random(k, n)), c(threads, Mat(m, n));
  std::vector<double> times;
  for (int rep = 0; rep < 5; ++rep) {
    const auto t = Clock::now();
    pool->ParallelFor(0, threads, [&](int64_t lo, int64_t hi, int) {
      for (int64_t i = lo; i < hi; ++i)
        for (int r = 0; r < reps; ++r) c[i].noalias() = a[i] * b[i];
    });
    times.push_back(MsSince(t));
  }
  const double flops = 2.0 * m * k * n * reps * threads;
  return flops / (Median(times) * 1e-3) * 1e-9;
}

// "AnonHugePages: … kB" of this process (whether the tables got transparent huge pages).
std::string HugePageLine() {
  FILE* f = std::fopen("/proc/self/smaps_rollup", "r");
  if (!f) return "huge pages: unknown";
  char line[256];
  std::string result = "huge pages: none";
  while (std::fgets(line, sizeof line, f))
    if (std::strncmp(line, "AnonHugePages:", 14) == 0) result = std::string(line, std::strlen(line) - 1);
  std::fclose(f);
  return result;
}

struct Args {
  int threads = 0;
  int reps = 9;
  int64_t samples = 1 << 16;
  int64_t paper_samples = 4096;
  int log2_table = 19;
};

Args ParseArgs(int argc, char** argv) {
  Args a;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i];
    const long long v = std::atoll(argv[i + 1]);
    if (k == "--threads") a.threads = static_cast<int>(v);
    else if (k == "--reps") a.reps = static_cast<int>(std::max(1LL, v));
    else if (k == "--samples") a.samples = std::max(1024LL, v);
    else if (k == "--paper-samples") a.paper_samples = std::max(256LL, v);
    else if (k == "--log2-table") a.log2_table = static_cast<int>(v);
  }
  return a;
}

// Rays from an orbit of cameras towards the box centre; the grid has a "plant" blob occupied
// (a sphere of radius 0.3 around the centre and a thin stem), as after occupancy pruning.
void MakeScene(int64_t n_rays, OccupancyGrid* grid, std::vector<float>* o, std::vector<float>* d) {
  const int r = grid->resolution();
  std::vector<float> ema(size_t(r) * r * r, 0.0f);
  for (int k = 0; k < r; ++k)
    for (int j = 0; j < r; ++j)
      for (int i = 0; i < r; ++i) {
        const float x = (i + 0.5f) / r - 0.5f, y = (j + 0.5f) / r - 0.5f, z = (k + 0.5f) / r - 0.5f;
        const bool blob = x * x + y * y + (z - 0.1f) * (z - 0.1f) < 0.09f;
        const bool stem = x * x + y * y < 0.0009f && z < 0.1f;
        if (blob || stem) ema[grid->CellIndex(i, j, k)] = 1.0f;
      }
  grid->SetDensityEma(ema);
  Rng rng(7);
  o->clear();
  d->clear();
  for (int64_t i = 0; i < n_rays; ++i) {
    const float az = 6.2831853f * rng.Uniform(), el = 0.2f + 0.6f * rng.Uniform();
    const Eigen::Vector3f origin(0.5f + 1.5f * std::cos(az) * std::cos(el),
                                 0.5f + 1.5f * std::sin(az) * std::cos(el), 0.5f + 1.5f * std::sin(el));
    const Eigen::Vector3f target(0.5f + 0.5f * (rng.Uniform() - 0.5f),
                                 0.5f + 0.5f * (rng.Uniform() - 0.5f), 0.5f + 0.5f * (rng.Uniform() - 0.5f));
    const Eigen::Vector3f dir = (target - origin).normalized();
    for (int a = 0; a < 3; ++a) o->push_back(origin[a]), d->push_back(dir[a]);
  }
}

int Run(const Args& args) {
  ThreadPool pool(args.threads);
  const int T = pool.num_threads();
  fmt::print("field bench: {} thread(s), {} reps (median), target batch {} samples\n", T, args.reps,
             args.samples);
  ThreadPool one(1);
  const double gemm1 = GemmGflops(1, &one);
  const double gemmT = GemmGflops(T, &pool);
  fmt::print("Eigen float GEMM 4096x64*64x64: {:.1f} GFLOP/s on 1 thread, {:.1f} on {}\n", gemm1,
             gemmT, T);

  // ---- fast preset field on a marched batch ----
  auto field_ptr = MakeField(
      Json{{"otype", "HashGridField"}, {"encoding", {{"log2_hashmap_size", args.log2_table}}}}, 1);
  auto* field = dynamic_cast<DualHeadField*>(field_ptr.get());
  field->SetThreadPool(&pool);
  field->SetMeasureTimings(true);
  OccupancyGridOptions go;
  go.resolution = 128;
  OccupancyGrid grid(go);
  std::vector<float> origins, dirs;
  const SceneBox box;  // unit box = world
  MarchOptions mo;     // √3/512 step
  RaySamples samples;
  // Find the ray count that gives about args.samples samples.
  int64_t n_rays = 4096;
  for (int it = 0; it < 6; ++it) {
    MakeScene(n_rays, &grid, &origins, &dirs);
    MarchRays(origins.data(), dirs.data(), n_rays, box, &grid, mo, 1, &samples, &pool);
    const double per_ray = double(samples.NumSamples()) / n_rays;
    const int64_t next = std::max<int64_t>(64, int64_t(args.samples / std::max(per_ray, 1.0)));
    if (std::abs(next - n_rays) < n_rays / 50) break;
    n_rays = next;
  }
  const int64_t n = samples.NumSamples();
  fmt::print("{}\n", HugePageLine());
  fmt::print("batch: {} rays, {} samples ({:.1f} per ray), occupied cells {:.1f}%\n", n_rays, n,
             double(n) / n_rays, 100.0 * grid.OccupiedFraction());

  auto ws = field->MakeWorkspace();
  FieldOutput out;
  RayOutput rays_out;
  SampleGrad sg;
  train::AdamOptions adam_options;
  adam_options.weight_decay = 1e-6;  // as resources/presets/fast.json
  train::Adam adam(adam_options);
  std::vector<float> d_rgb_ray(3 * n_rays);
  // Each kernel: wall ms and process CPU ms (all threads). CPU time is what the kernel costs;
  // on a loaded machine wall time also counts waiting for a core.
  struct Kernel {
    Kernel(const char* n) : name(n) {}  // NOLINT: implicit, for the brace list below
    const char* name;
    std::vector<double> wall, cpu;
  };
  std::vector<Kernel> kernels = {{"march (occupancy-guided)"},  {"field forward"},
                                 {"  encoding forward"},        {"  MLPs forward (+heads)"},
                                 {"composite forward"},         {"composite backward"},
                                 {"field backward"},            {"  MLPs backward"},
                                 {"  grad reduction"},          {"  encoding backward"},
                                 {"Adam (lazy hash + dense MLP)"}, {"zero grad"},
                                 {"step total"}};
  auto timed = [&](int k, int rep, const std::function<void()>& fn) {
    const auto t = Clock::now();
    const double c = CpuMs();
    fn();
    if (rep > 0) {
      kernels[k].wall.push_back(MsSince(t));
      kernels[k].cpu.push_back(CpuMs() - c);
    }
  };
  size_t touched = 0;
  for (int rep = 0; rep <= args.reps; ++rep) {
    const auto t0 = Clock::now();
    const double c0 = CpuMs();
    CompositeInput in;
    timed(0, rep, [&] {
      MarchRays(origins.data(), dirs.data(), n_rays, box, &grid, mo, rep, &samples, &pool);
    });
    timed(11, rep, [&] { field->ZeroGrad(); });
    timed(1, rep, [&] {
      field->Forward(samples.positions.data(), samples.directions.data(), n,
                     DropoutMode::PerSample(rep), &out, ws.get());
    });
    const auto ft = field->timings();
    in.offsets = samples.offsets.data();
    in.n_rays = n_rays;
    in.sigma = out.sigma.data();
    in.rgb = out.rgb.data();
    in.beta = out.beta.data();
    in.t_start = samples.t_start.data();
    in.t_end = samples.t_end.data();
    in.beta_min = 1e-3f;
    timed(4, rep, [&] { CompositeForward(in, &rays_out, &pool); });
    for (int64_t i = 0; i < 3 * n_rays; ++i) d_rgb_ray[i] = (rays_out.rgb[i] - 0.5f) / n_rays;
    CompositeGrad cg;
    cg.d_rgb = d_rgb_ray.data();
    timed(5, rep, [&] { CompositeBackward(in, rays_out, cg, &sg, &pool); });
    timed(6, rep, [&] {
      field->Backward(sg.d_sigma.data(), sg.d_rgb.data(), sg.d_beta.data(), ws.get());
    });
    const auto bt = field->timings();
    touched = field->hash_grid()->table()->touched_rows.size();
    timed(10, rep, [&] { adam.Step(train::MakeParamViews(field->Parameters()), 1e-2, &pool); });
    if (rep == 0) continue;  // warm-up
    kernels[12].wall.push_back(MsSince(t0));
    kernels[12].cpu.push_back(CpuMs() - c0);
    const double parts[] = {ft.enc_fwd, ft.mlp_fwd, bt.mlp_bwd, bt.reduce, bt.enc_bwd};
    const int index[] = {2, 3, 7, 8, 9};
    for (int k = 0; k < 5; ++k) kernels[index[k]].cpu.push_back(parts[k]);
  }
  // Same run, the MLPs on Eigen instead of the AVX-512 small-matrix kernels (the old path): CPU
  // ms of the MLP parts of forward and backward, for the ratio.
  std::vector<double> eigen_fwd, eigen_bwd, fused_fwd, fused_bwd;
  for (int pass = 0; pass < 2; ++pass) {
    Mlp::SetFusedKernelsEnabled(pass == 1);
    for (int rep = 0; rep <= args.reps; ++rep) {
      field->ZeroGrad();
      field->Forward(samples.positions.data(), samples.directions.data(), n,
                     DropoutMode::PerSample(rep), &out, ws.get());
      const double f = field->timings().mlp_fwd;
      field->Backward(sg.d_sigma.data(), sg.d_rgb.data(), sg.d_beta.data(), ws.get());
      if (rep == 0) continue;
      (pass == 0 ? eigen_fwd : fused_fwd).push_back(f);
      (pass == 0 ? eigen_bwd : fused_bwd).push_back(field->timings().mlp_bwd);
    }
  }
  Mlp::SetFusedKernelsEnabled(true);
  field->ZeroGrad();
  // Occupancy update cost (2^16 random + 2^16 occupied cells of 128³), amortised over 16 steps.
  OccupancyGridOptions go_upd = go;
  go_upd.warmup_updates = 0;
  OccupancyGrid upd(go_upd);
  Kernel occ{"occupancy update (every 16 steps)"};
  for (int rep = 0; rep < 3; ++rep) {
    const auto t = Clock::now();
    const double c = CpuMs();
    upd.Update(*field, rep, &pool);
    occ.wall.push_back(MsSince(t));
    occ.cpu.push_back(CpuMs() - c);
  }
  kernels.push_back(occ);
  fmt::print("\nfast preset (HashGridField, 16 levels x 2, 2^{} table, trunk 1x64, colour 2x64)\n",
             args.log2_table);
  fmt::print("touched hash rows per step: {} of {}\n", touched,
             field->hash_grid()->table()->values.size() / 2);
  fmt::print("{:<36} {:>9} {:>9}\n", "kernel (one batch)", "wall ms", "CPU ms");
  for (const Kernel& k : kernels) {
    if (k.wall.empty()) {
      fmt::print("{:<36} {:>9} {:>9.2f}\n", k.name, "", Median(k.cpu));
    } else {
      fmt::print("{:<36} {:>9.2f} {:>9.2f}\n", k.name, Median(k.wall), Median(k.cpu));
    }
  }
  const double total = Median(kernels[12].wall), total_cpu = Median(kernels[12].cpu);
  const double amortised = total + Median(occ.wall) / 16.0;
  const double amortised_cpu = total_cpu + Median(occ.cpu) / 16.0;
  fmt::print("MLP kernels, same batch, CPU ms fwd / bwd: AVX-512 small-matrix {:.2f} / {:.2f}, "
             "Eigen {:.2f} / {:.2f} (ratio {:.2f}x){}\n",
             Median(fused_fwd), Median(fused_bwd), Median(eigen_fwd), Median(eigen_bwd),
             (Median(eigen_fwd) + Median(eigen_bwd)) / (Median(fused_fwd) + Median(fused_bwd)),
             field->trunk().UsesFusedKernels() ? "" : " [kernels not used: no AVX-512]");
  fmt::print("samples/s, whole step incl. amortised occupancy: {:.3f} M (wall), {:.3f} M at "
             "CPU time / {} threads\n",
             n / (amortised * 1e-3) * 1e-6, n / (amortised_cpu / T * 1e-3) * 1e-6, T);
  const double fb = Median(kernels[1].wall) + Median(kernels[6].wall);
  const double fb_cpu = Median(kernels[1].cpu) + Median(kernels[6].cpu);
  fmt::print("samples/s, field forward+backward only:         {:.3f} M (wall), {:.3f} M at "
             "CPU time / {} threads\n",
             n / (fb * 1e-3) * 1e-6, n / (fb_cpu / T * 1e-3) * 1e-6, T);

  // ---- paper preset field (8x256 MLP, frequency encoding) ----
  auto paper = MakeField(Json{{"otype", "NerfMlpField"}}, 2);
  paper->SetThreadPool(&pool);
  const int64_t np = args.paper_samples;
  std::vector<float> px(3 * np), pd(3 * np);
  Rng rng(3);
  for (int64_t i = 0; i < np; ++i) {
    for (int a = 0; a < 3; ++a) px[3 * i + a] = rng.Uniform();
    pd[3 * i] = 0.0f, pd[3 * i + 1] = 0.6f, pd[3 * i + 2] = 0.8f;
  }
  auto pws = paper->MakeWorkspace();
  FieldOutput pout;
  std::vector<float> gs(np, 1e-3f), gc(3 * np, 1e-3f), gb(np, 1e-3f);
  std::vector<double> t_paper_f, t_paper_b, c_paper;
  for (int rep = 0; rep <= std::max(2, args.reps / 3); ++rep) {
    const double c = CpuMs();
    auto t = Clock::now();
    paper->Forward(px.data(), pd.data(), np, DropoutMode::PerSample(rep), &pout, pws.get());
    const double f = MsSince(t);
    t = Clock::now();
    paper->Backward(gs.data(), gc.data(), gb.data(), pws.get());
    const double b = MsSince(t);
    if (rep == 0) continue;
    t_paper_f.push_back(f);
    t_paper_b.push_back(b);
    c_paper.push_back(CpuMs() - c);
  }
  const double pf = Median(t_paper_f), pb = Median(t_paper_b);
  fmt::print("CPU ms forward+backward: {:.2f} ({:.1f} k samples/s at CPU time / {} threads)\n",
             Median(c_paper), np / (Median(c_paper) / T * 1e-3) * 1e-3, T);
  const double mlp_flops = 2.0 * 3.0 * double(paper->NumParameters()) * np;  // ≈ fwd + 2× bwd
  fmt::print("\npaper preset (NerfMlpField 8x256 + skip, colour 1x128), batch {} samples\n", np);
  fmt::print("forward {:.2f} ms, backward {:.2f} ms (wall)\n", pf, pb);
  fmt::print("samples/s forward+backward: {:.1f} k  (~{:.1f} GFLOP/s)\n", np / ((pf + pb) * 1e-3) * 1e-3,
             mlp_flops / ((pf + pb) * 1e-3) * 1e-9);
  // The one line to quote (issue #5 target: fast whole step >= 0.8 M samples/s on 2 cores).
  double load[1] = {0.0};
  if (getloadavg(load, 1) != 1) load[0] = -1.0;
  fmt::print("\nRESULT threads={} load={:.1f} fast_whole_step={:.3f} M samples/s (wall; {:.3f} at "
             "CPU/{}) paper_field_fwd_bwd={:.1f} k samples/s (wall)\n",
             T, load[0], n / (amortised * 1e-3) * 1e-6, n / (amortised_cpu / T * 1e-3) * 1e-6, T,
             np / ((pf + pb) * 1e-3) * 1e-3);
  return 0;
}

}  // namespace
}  // namespace plantnerf

int main(int argc, char** argv) { return plantnerf::Run(plantnerf::ParseArgs(argc, argv)); }
