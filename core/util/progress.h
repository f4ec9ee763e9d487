// Progress reporting for long work: a bar with rate and ETA on a TTY, plain periodic lines
// otherwise (CI logs, pipes), and a callback for the GUI. Thread-safe: Add() may be called from
// worker threads.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>

namespace plantnerf {

// A snapshot of a running task, handed to progress callbacks.
struct ProgressState {
  std::string label;       // what is running, e.g. "decode video"
  int64_t done = 0;        // units finished
  int64_t total = 0;       // units in all; 0 when unknown
  double elapsed_s = 0.0;  // wall time since the reporter was made
  double rate = 0.0;       // units per second so far
  double eta_s = -1.0;     // seconds left; negative when unknown
  bool finished = false;   // true on the last call (Finish() or destruction)
  std::string unit = "it"; // unit name for display ("frames", "it")
};

// Called on every (throttled) update and once when the task finishes.
using ProgressCallback = std::function<void(const ProgressState&)>;

// Where progress goes when no callback is given to a reporter.
enum class ProgressOutput {
  kAuto,    // a bar on stderr if it is a TTY, plain lines otherwise
  kBar,     // always a redrawn bar (\r)
  kLines,   // plain lines, at most one every `line_interval_s`
  kSilent,  // nothing
};

// Sets the process-wide default output for reporters without a callback (CLI: kAuto; tests and
// --json runs: kSilent).
void SetDefaultProgressOutput(ProgressOutput output);

// Reports progress on one task. Updates are throttled (bar: 10 Hz, lines: every 5 s) so callers
// may call Add() in tight loops.
class ProgressReporter {
 public:
  // `total` may be 0 when unknown. With a callback, the callback receives every update and
  // nothing is printed.
  ProgressReporter(std::string label, int64_t total, std::string unit = "it",
                   ProgressCallback callback = nullptr);
  // Calls Finish() if it was not called.
  ~ProgressReporter();
  ProgressReporter(const ProgressReporter&) = delete;
  ProgressReporter& operator=(const ProgressReporter&) = delete;

  // Adds `n` finished units.
  void Add(int64_t n = 1);
  // Sets the number of finished units.
  void Set(int64_t done);
  // Changes the total (e.g. when a video's frame count turns out wrong).
  void SetTotal(int64_t total);
  // Marks the task finished and emits the final state.
  void Finish();
  // The current state.
  ProgressState State() const;

  // Formats a state as one line: "label  [=====>    ]  42/100 frames  35.1 frames/s  ETA 2s".
  static std::string FormatLine(const ProgressState& state, int bar_width);

 private:
  ProgressState StateLocked() const;
  void EmitLocked(bool force);

  mutable std::mutex mutex_;
  std::string label_;
  std::string unit_;
  int64_t done_ = 0;
  int64_t total_ = 0;
  bool finished_ = false;
  ProgressCallback callback_;
  ProgressOutput output_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_emit_;
};

}  // namespace plantnerf
