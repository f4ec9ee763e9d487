#include "core/util/progress.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>

namespace plantnerf {
namespace {

std::atomic<int> g_default_output{static_cast<int>(ProgressOutput::kAuto)};

ProgressOutput ResolveOutput() {
  auto output = static_cast<ProgressOutput>(g_default_output.load());
  if (output == ProgressOutput::kAuto) {
    output = isatty(fileno(stderr)) ? ProgressOutput::kBar : ProgressOutput::kLines;
  }
  return output;
}

std::string FormatDuration(double s) {
  if (s < 0) return "?";
  const int64_t t = static_cast<int64_t>(s + 0.5);
  if (t < 60) return fmt::format("{}s", t);
  if (t < 3600) return fmt::format("{}m{:02d}s", t / 60, t % 60);
  return fmt::format("{}h{:02d}m", t / 3600, (t % 3600) / 60);
}

}  // namespace

void SetDefaultProgressOutput(ProgressOutput output) {
  g_default_output = static_cast<int>(output);
}

ProgressReporter::ProgressReporter(std::string label, int64_t total, std::string unit,
                                   ProgressCallback callback)
    : label_(std::move(label)),
      unit_(std::move(unit)),
      total_(std::max<int64_t>(total, 0)),
      callback_(std::move(callback)),
      output_(ResolveOutput()),
      start_(std::chrono::steady_clock::now()),
      last_emit_(start_ - std::chrono::hours(1)) {}

ProgressReporter::~ProgressReporter() { Finish(); }

void ProgressReporter::Add(int64_t n) {
  std::lock_guard<std::mutex> lock(mutex_);
  done_ += n;
  EmitLocked(false);
}

void ProgressReporter::Set(int64_t done) {
  std::lock_guard<std::mutex> lock(mutex_);
  done_ = done;
  EmitLocked(false);
}

void ProgressReporter::SetTotal(int64_t total) {
  std::lock_guard<std::mutex> lock(mutex_);
  total_ = std::max<int64_t>(total, 0);
}

void ProgressReporter::Finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  finished_ = true;
  EmitLocked(true);
}

ProgressState ProgressReporter::State() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return StateLocked();
}

ProgressState ProgressReporter::StateLocked() const {
  ProgressState s;
  s.label = label_;
  s.unit = unit_;
  s.done = done_;
  s.total = total_;
  s.finished = finished_;
  s.elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  s.rate = s.elapsed_s > 0 ? static_cast<double>(done_) / s.elapsed_s : 0.0;
  if (total_ > 0 && s.rate > 0) s.eta_s = static_cast<double>(total_ - done_) / s.rate;
  if (finished_) s.eta_s = 0.0;
  return s;
}

std::string ProgressReporter::FormatLine(const ProgressState& s, int bar_width) {
  std::string line = s.label;
  if (bar_width > 0 && s.total > 0) {
    const double frac = std::clamp(static_cast<double>(s.done) / s.total, 0.0, 1.0);
    const int fill = static_cast<int>(frac * bar_width);
    line += "  [" + std::string(fill, '=') + (fill < bar_width ? ">" : "") +
            std::string(std::max(0, bar_width - fill - 1), ' ') + "]";
  }
  if (s.total > 0) {
    line += fmt::format("  {}/{} {}", s.done, s.total, s.unit);
  } else {
    line += fmt::format("  {} {}", s.done, s.unit);
  }
  line += fmt::format("  {:.1f} {}/s", s.rate, s.unit);
  if (s.finished) {
    line += fmt::format("  done in {}", FormatDuration(s.elapsed_s));
  } else if (s.eta_s >= 0) {
    line += "  ETA " + FormatDuration(s.eta_s);
  }
  return line;
}

void ProgressReporter::EmitLocked(bool force) {
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_emit_).count();
  if (callback_) {
    if (force || since >= 0.05) {
      last_emit_ = now;
      callback_(StateLocked());
    }
    return;
  }
  switch (output_) {
    case ProgressOutput::kSilent:
    case ProgressOutput::kAuto:
      return;
    case ProgressOutput::kBar:
      if (force || since >= 0.1) {
        last_emit_ = now;
        std::fprintf(stderr, "\r%s\033[K%s", FormatLine(StateLocked(), 30).c_str(),
                     finished_ ? "\n" : "");
        std::fflush(stderr);
      }
      return;
    case ProgressOutput::kLines:
      if (force || since >= 5.0) {
        last_emit_ = now;
        std::fprintf(stderr, "%s\n", FormatLine(StateLocked(), 0).c_str());
        std::fflush(stderr);
      }
      return;
  }
}

}  // namespace plantnerf
