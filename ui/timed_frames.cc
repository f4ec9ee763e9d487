#include "ui/timed_frames.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <numeric>
#include <thread>

#include "core/util/file.h"

namespace plantnerf::ui {
namespace {

constexpr int kTotal = FrameTimings::kParts - 1;

}  // namespace

void FrameTimeStats::Add(const FrameTimings& timings, double start_s) {
  frames_.push_back(timings);
  starts_.push_back(start_s);
}

double FrameTimeStats::Quantile(int part, double q) const {
  if (frames_.empty()) return 0.0;
  std::vector<double> v;
  v.reserve(frames_.size());
  for (const auto& f : frames_) v.push_back(f.Value(part));
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

double FrameTimeStats::Mean(int part) const {
  if (frames_.empty()) return 0.0;
  double sum = 0.0;
  for (const auto& f : frames_) sum += f.Value(part);
  return sum / static_cast<double>(frames_.size());
}

std::string FrameTimeStats::Report(const std::string& what, int slowest) const {
  if (frames_.empty()) return what + ": no frames\n";
  std::string out = fmt::format(
      "{}: {} frames, frame time (incl. read-back) mean {:.1f} ms, median {:.1f} ms, p95 {:.1f} "
      "ms, max {:.1f} ms\n",
      what, frames_.size(), Mean(kTotal), Quantile(kTotal, 0.5), Quantile(kTotal, 0.95),
      MaxTotal());
  out += fmt::format("  {:<15} {:>8} {:>8} {:>8}\n", "part (ms)", "mean", "p95", "max");
  const FrameTimings names;
  for (int p = 0; p < FrameTimings::kParts; ++p) {
    out += fmt::format("  {:<15} {:>8.2f} {:>8.2f} {:>8.2f}\n", names.Name(p), Mean(p),
                       Quantile(p, 0.95), Quantile(p, 1.0));
  }
  std::vector<size_t> order(frames_.size());
  std::iota(order.begin(), order.end(), size_t{0});
  const size_t n = std::min(order.size(), static_cast<size_t>(std::max(0, slowest)));
  std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(n), order.end(),
                    [&](size_t a, size_t b) { return frames_[a].total > frames_[b].total; });
  for (size_t i = 0; i < n; ++i) {
    const FrameTimings& f = frames_[order[i]];
    std::string parts;
    for (int p = 0; p < kTotal; ++p) {
      if (f.Value(p) >= 0.05) parts += fmt::format(" {} {:.1f}", f.Name(p), f.Value(p));
    }
    out += fmt::format("  slow frame #{}: {:.1f} ms ={}\n", order[i], f.total, parts);
  }
  return out;
}

void FrameTimeStats::WriteCsv(const std::string& path) const {
  std::string csv = "frame,start_s";
  const FrameTimings names;
  for (int p = 0; p < FrameTimings::kParts; ++p) csv += fmt::format(",{}", names.Name(p));
  csv += "\n";
  for (size_t i = 0; i < frames_.size(); ++i) {
    csv += fmt::format("{},{:.6f}", i, starts_[i]);
    for (int p = 0; p < FrameTimings::kParts; ++p) csv += fmt::format(",{:.3f}", frames_[i].Value(p));
    csv += "\n";
  }
  WriteFileAtomic(path, csv);
}

void PaceFrame(std::chrono::steady_clock::time_point frame_start, double fps) {
  if (!(fps > 0)) return;
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(1.0 / fps));
  std::this_thread::sleep_until(frame_start + period);
}

FrameTimeStats RenderTimedFrames(UiRenderer& renderer, AppState& state, UiOptions& ui_options,
                                 const TimedFramesOptions& options,
                                 const std::function<bool(int)>& before_frame) {
  using Clock = std::chrono::steady_clock;
  FrameTimeStats stats;
  for (int i = 0; before_frame(i); ++i) {
    const Clock::time_point t0 = Clock::now();
    renderer.RenderOffscreen(state, ui_options, options.width, options.height);
    if (i >= options.skip) {
      stats.Add(renderer.last_timings(),
                std::chrono::duration<double>(t0.time_since_epoch()).count());
    }
    PaceFrame(t0, options.fps);
  }
  return stats;
}

}  // namespace plantnerf::ui
