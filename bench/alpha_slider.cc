// The viewer's α slider: ui::SetAlpha on a view of W×H pixels with ground truth, as a slider
// move does it — q̂(α), the half-width map and the coverage of the current view (its scores
// are cached: they do not depend on α). The first call after a view change builds the cache;
// it is timed on its own.
//   build/bin/bench_alpha_slider [--size 800] [--repeats 200] [--calibration 100000]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/conformal/quantile.h"
#include "core/util/rng.h"
#include "ui/app_state.h"

namespace {
using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}
double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}
}  // namespace

int main(int argc, char** argv) {
  using namespace plantnerf;
  int size = 800, repeats = 200, calibration = 100000;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    const int v = std::atoi(argv[i + 1]);
    if (a == "--size") size = v;
    else if (a == "--repeats") repeats = v;
    else if (a == "--calibration") calibration = v;
  }
  Rng rng(Rng::kDefaultSeed);
  ui::AppState state;
  const size_t n = static_cast<size_t>(size) * size;
  ui::ViewMaps& m = state.maps.view;
  m.width = m.height = size;
  m.rgb.resize(3 * n);
  m.gt.resize(3 * n);
  m.u_al.resize(n);
  m.u_ep.resize(n);
  m.u_total.resize(n);
  m.depth.assign(n, 1.0f);
  for (size_t i = 0; i < n; ++i) {
    m.u_al[i] = static_cast<float>(std::exp(rng.Uniform(std::log(1e-4), std::log(1e-1))));
    m.u_ep[i] = 0.1f * m.u_al[i];
    m.u_total[i] = m.u_al[i] + m.u_ep[i];
    for (int c = 0; c < 3; ++c) {
      m.gt[3 * i + c] = static_cast<float>(rng.Uniform(0.0, 1.0));
      m.rgb[3 * i + c] = m.gt[3 * i + c] + static_cast<float>(std::sqrt(m.u_total[i]) * rng.Normal());
    }
  }
  ++state.maps.revision;
  std::vector<float> scores(calibration);
  for (float& s : scores) s = static_cast<float>(std::abs(rng.Normal()) * 1.5);
  state.interval.quantile = conformal::ConformalQuantile(scores);

  const auto a = Clock::now();
  ui::SetAlpha(0.1, &state);  // builds the score cache of the view
  const auto b = Clock::now();
  std::printf("view %dx%d with ground truth, %d calibration scores\n", size, size, calibration);
  std::printf("first SetAlpha after a view change (scores + sort): %8.2f ms\n", Ms(a, b));
  // Without the cache every move recomputes and re-sorts the view's scores (the viewer before the
  // cache): the same moves, timed in the same run.
  for (const bool cached : {false, true}) {
    std::vector<double> times;
    double checksum = 0.0;
    for (int r = 0; r < repeats; ++r) {
      const double alpha = 0.01 + 0.98 * r / std::max(1, repeats - 1);
      if (!cached) state.interval.score_cache = {};
      const auto t0 = Clock::now();
      ui::SetAlpha(alpha, &state);
      const auto t1 = Clock::now();
      times.push_back(Ms(t0, t1));
      checksum += state.interval.coverage + state.interval.half_width[r % n];
    }
    std::sort(times.begin(), times.end());
    std::printf("slider move, %s (q̂ + half-width map + view coverage): median %7.3f ms, "
                "max %7.3f ms over %d moves (checksum %.4g)\n",
                cached ? "scores cached  " : "scores re-sorted", Median(times), times.back(),
                repeats, checksum);
  }
  return 0;
}
