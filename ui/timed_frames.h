// Timed offscreen UI frames: the loop that the headless viewer (--frames, --train, --bench-train)
// and the frame-time tests share, and the statistics of its frames (mean / median / p95 / max of
// the whole frame and of each part, ui::FrameTimings), so a slow frame can be traced to its part.
#pragma once

#include <chrono>
#include <functional>
#include <string>
#include <vector>

#include "ui/app_state.h"
#include "ui/panels.h"
#include "ui/ui_renderer.h"

namespace plantnerf::ui {

// Frame times of a run of frames.
class FrameTimeStats {
 public:
  // Records one frame that started at `start_s` (seconds on std::chrono::steady_clock, which is
  // CLOCK_MONOTONIC on Linux, so frames line up with other programs' timestamps).
  void Add(const FrameTimings& timings, double start_s = 0.0);
  // Frames recorded.
  size_t size() const { return frames_.size(); }
  // Quantile q in [0, 1] of part `part` (FrameTimings::Value index; kParts − 1: the total), ms
  // (nearest rank; 0 without frames).
  double Quantile(int part, double q) const;
  // Mean of a part, ms (0 without frames).
  double Mean(int part) const;
  // The whole frame's maximum, ms.
  double MaxTotal() const { return Quantile(FrameTimings::kParts - 1, 1.0); }
  // "<what>: N frames, frame time mean … ms, median …, p95 …, max …" and, below it, a table of
  // every part (mean, p95, max) and the parts of the slowest `slowest` frames.
  std::string Report(const std::string& what, int slowest = 3) const;
  // Writes one CSV row per frame: "frame,start_s,<every part>,total" (ms), through a temporary
  // file renamed into place (util::WriteFileAtomic; throws UserError naming the path).
  void WriteCsv(const std::string& path) const;

 private:
  std::vector<FrameTimings> frames_;
  std::vector<double> starts_;  // start of each frame, steady_clock seconds
};

// Sleeps until 1/fps seconds after `frame_start` (fps ≤ 0: returns at once): frames that start
// at most fps times a second.
void PaceFrame(std::chrono::steady_clock::time_point frame_start, double fps);

// Options of RenderTimedFrames.
struct TimedFramesOptions {
  int width = 1280;   // frame size, pixels (> 0)
  int height = 800;
  double fps = 0.0;   // frames start at most this often (0: back to back)
  int skip = 1;       // frames not recorded at the start (the first lays ImGui out)
};

// Renders offscreen frames with `renderer` while `before_frame(i)` (called before frame i, where
// it may change the state) returns true; records each frame's timings after the first
// options.skip. Pacing sleeps are not part of a frame's time.
FrameTimeStats RenderTimedFrames(UiRenderer& renderer, AppState& state, UiOptions& ui_options,
                                 const TimedFramesOptions& options,
                                 const std::function<bool(int)>& before_frame);

}  // namespace plantnerf::ui
