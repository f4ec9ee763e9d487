// Benchmark of the α slider's work (issue 6, acceptance 3): q̂(α) lookup plus the interval
// half-width map of an 800×800 view must take ≤ 5 ms. Also times the one-off work around it
// (sorting the calibration scores, saving/loading the store, ECE and AUSE on a view).
//
//   bench_conformal [--rays N] [--width W] [--height H] [--repeats R] [--threads T]
//   bench_conformal --coverage-study 1
//
// Prints one line per measurement (median and max over R repeats, milliseconds) and exits with
// status 1 when the slider median exceeds 5 ms. --coverage-study prints the synthetic-score
// coverage tables of docs/results.md instead (seeded; no timing).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "core/conformal/calibration_store.h"
#include "core/conformal/interval.h"
#include "core/conformal/metrics.h"
#include "core/conformal/quantile.h"
#include "core/conformal/risk_control.h"
#include "core/util/rng.h"
#include "core/util/threads.h"

namespace {

using Clock = std::chrono::steady_clock;
using namespace plantnerf;
using namespace plantnerf::conformal;

double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

struct Stats {
  double median = 0.0;
  double max = 0.0;
};

Stats Summarise(std::vector<double> t) {
  std::sort(t.begin(), t.end());
  return {t[t.size() / 2], t.back()};
}

// Coverage of split conformal on synthetic scores (docs/results.md): (a) i.i.d. scores, where the
// finite-sample bounds must hold; (b) plants with a plant-level error scale (rays correlated
// within a plant), where pooled ray-level calibration on few plants scatters per plant, and
// plant-level risk control with more plants bounds the expected per-plant miss fraction.
void CoverageStudy() {
  Rng rng(20261214);
  std::printf("(a) i.i.d. scores, 20000 splits of n calibration + 1 test score\n");
  std::printf(
      "| n | alpha | mean coverage | k/(n+1) | bounds [1-a, 1-a+1/(n+1)] "
      "|\n|---|---|---|---|---|\n");
  for (int n : {19, 99, 999}) {
    for (double alpha : {0.05, 0.10, 0.15, 0.20}) {
      const int splits = 20000;
      int covered = 0;
      std::vector<float> cal(n);
      double expected = 0.0;
      for (int s = 0; s < splits; ++s) {
        for (float& v : cal) v = static_cast<float>(std::abs(rng.Normal()));
        const float test = static_cast<float>(std::abs(rng.Normal()));
        const ConformalQuantile q(cal);
        covered += test <= q.Quantile(alpha);
        expected = q.ExpectedCoverage(alpha);
      }
      std::printf("| %d | %.2f | %.4f | %.4f | [%.4f, %.4f] |\n", n, alpha,
                  static_cast<double>(covered) / splits, expected, 1 - alpha,
                  std::min(1.0, 1 - alpha + 1.0 / (n + 1)));
    }
  }
  // (b) Plants: scale_i = exp(0.3·N(0,1)) shared by a plant's rays; residual e = 1.5·scale·σ·‖z‖
  // (MC-Dropout overconfident by 1.5×); 2000 rays per plant; 400 random draws of plants.
  auto make_plant = [&](const std::string& name) {
    PlantScores p{name, {}};
    const double scale = std::exp(0.3 * rng.Normal());
    for (int j = 0; j < 2000; ++j) {
      const double x = rng.Normal(), y = rng.Normal(), z = rng.Normal();
      p.scores.push_back(static_cast<float>(1.5 * scale * std::sqrt(x * x + y * y + z * z)));
    }
    return p;
  };
  std::printf(
      "\n(b) plant-correlated scores, 400 draws of calibration + 3 test plants, alpha = 0.10\n");
  std::printf(
      "| calibration plants | method | mean pooled cov. | per-plant cov. 5th-95th pct | "
      "test plants below 85 %% | mean plant miss |\n|---|---|---|---|---|---|\n");
  for (int n_cal : {3, 19}) {
    for (int method = 0; method < 3; ++method) {  // 0 conformal, 1 CRC, 2 uncalibrated
      if (method == 1 && n_cal < 9) continue;     // CRC infeasible for α = 0.1 with < 9 plants
      double pooled_sum = 0.0, miss_sum = 0.0;
      int below = 0, count = 0;
      std::vector<double> per_plant;
      for (int draw = 0; draw < 400; ++draw) {
        std::vector<PlantScores> cal;
        for (int i = 0; i < n_cal; ++i) cal.push_back(make_plant("c"));
        double q = 2.5003;  // χ₃⁻¹(0.9)
        if (method == 0) q = ConformalQuantile(PooledScores(cal)).Quantile(0.1);
        if (method == 1) q = PlantRiskControl(cal).Threshold(0.1);
        int covered = 0, total = 0;
        for (int t = 0; t < 3; ++t) {
          const PlantScores test = make_plant("t");
          const double miss = MissFraction(test.scores, q);
          per_plant.push_back(1.0 - miss);
          below += (1.0 - miss) < 0.85;
          miss_sum += miss;
          ++count;
          covered += static_cast<int>(std::lround((1.0 - miss) * test.scores.size()));
          total += static_cast<int>(test.scores.size());
        }
        pooled_sum += static_cast<double>(covered) / total;
      }
      std::sort(per_plant.begin(), per_plant.end());
      const char* names[] = {"conformal (pooled rays)", "conformal_plant (CRC)",
                             "mc_dropout (uncal.)"};
      std::printf("| %d | %s | %.3f | %.3f-%.3f | %.1f %% | %.3f |\n", n_cal, names[method],
                  pooled_sum / 400, per_plant[per_plant.size() / 20],
                  per_plant[per_plant.size() * 19 / 20], 100.0 * below / count, miss_sum / count);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  int64_t rays = 1000000;
  int width = 800, height = 800, repeats = 200, threads = 2;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    const long v = std::strtol(argv[i + 1], nullptr, 10);
    if (a == "--rays")
      rays = v;
    else if (a == "--width")
      width = static_cast<int>(v);
    else if (a == "--height")
      height = static_cast<int>(v);
    else if (a == "--repeats")
      repeats = static_cast<int>(v);
    else if (a == "--threads")
      threads = static_cast<int>(v);
    else if (a == "--coverage-study") {
      CoverageStudy();
      return 0;
    }
  }
  Rng rng(Rng::kDefaultSeed);
  std::vector<float> scores(rays);
  for (float& s : scores) s = static_cast<float>(std::abs(rng.Normal()) * 1.5);
  const size_t pixels = static_cast<size_t>(width) * height;
  std::vector<float> u(pixels), half_width(pixels), errors(pixels);
  for (size_t i = 0; i < pixels; ++i) {
    u[i] = static_cast<float>(std::exp(rng.Uniform(std::log(1e-4), std::log(1e-1))));
    errors[i] = static_cast<float>(std::sqrt(u[i]) * std::abs(rng.Normal()));
  }

  auto t0 = Clock::now();
  const ConformalQuantile quantile(scores);
  auto t1 = Clock::now();
  std::printf("sort %lld calibration scores (one-off)      : %8.2f ms\n",
              static_cast<long long>(rays), Ms(t0, t1));

  // The slider: a new α each repeat, lookup + map.
  ThreadPool pool(threads);
  for (int pass = 0; pass < 2; ++pass) {
    ThreadPool* p = pass == 0 ? nullptr : &pool;
    std::vector<double> times;
    double checksum = 0.0;
    for (int r = 0; r < repeats; ++r) {
      const double alpha = 0.01 + 0.98 * r / std::max(1, repeats - 1);
      const auto a = Clock::now();
      const double q = quantile.Quantile(alpha);
      FillHalfWidthMap(u, q, kDefaultEpsilon, half_width, p);
      const auto b = Clock::now();
      times.push_back(Ms(a, b));
      checksum += half_width[r % pixels];
    }
    const Stats s = Summarise(times);
    std::printf(
        "slider: q̂(α) + half-width map %dx%d, %d thread(s): median %6.3f ms, max %6.3f ms"
        " (checksum %.3g)\n",
        width, height, pass == 0 ? 1 : pool.num_threads(), s.median, s.max, checksum);
    if (pass == 1 && s.median > 5.0) {
      std::printf("FAIL: slider median above 5 ms\n");
      return 1;
    }
  }

  // Lookup alone.
  {
    const auto a = Clock::now();
    double sum = 0.0;
    const int lookups = 1000000;
    for (int i = 0; i < lookups; ++i) sum += quantile.Quantile(0.001 + 0.998 * (i % 997) / 996.0);
    const auto b = Clock::now();
    std::printf("q̂(α) lookup alone                          : %8.1f ns (sum %.3g)\n",
                Ms(a, b) * 1e6 / lookups, sum);
  }

  // Store save / load.
  {
    const std::filesystem::path dir =
        std::filesystem::temp_directory_path() / "plantnerf_bench_cal";
    const std::vector<PlantScores> plants = {
        {"a", std::vector<float>(scores.begin(), scores.begin() + rays / 3)},
        {"b", std::vector<float>(scores.begin() + rays / 3, scores.begin() + 2 * rays / 3)},
        {"c", std::vector<float>(scores.begin() + 2 * rays / 3, scores.end())}};
    auto a = Clock::now();
    const CalibrationStore store = BuildCalibrationStore(plants, CalibrationOptions());
    auto b = Clock::now();
    SaveCalibrationStore(store, dir);
    auto c = Clock::now();
    const CalibrationStore loaded = LoadCalibrationStore(dir);
    auto d = Clock::now();
    std::printf("store of %lld scores: build %.1f ms, save %.1f ms, load+validate %.1f ms\n",
                static_cast<long long>(loaded.metadata.n), Ms(a, b), Ms(b, c), Ms(c, d));
    std::filesystem::remove_all(dir);
  }

  // Metrics on one view's rays.
  {
    std::vector<float> view_scores(pixels);
    for (size_t i = 0; i < pixels; ++i) view_scores[i] = errors[i] / std::sqrt(u[i] + 1e-6f);
    auto a = Clock::now();
    const ReliabilityCurve rel =
        ComputeReliability(view_scores, [&](double alpha) { return quantile.Quantile(alpha); });
    auto b = Clock::now();
    const SparsificationCurve sp = ComputeSparsification(errors, u);
    auto c = Clock::now();
    std::printf("ECE (99 levels) on %zu rays: %.1f ms (ece %.3f); AUSE: %.1f ms (ause %.4f)\n",
                pixels, Ms(a, b), rel.ece, Ms(b, c), sp.ause);
  }
  return 0;
}
