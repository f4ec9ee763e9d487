// The frame-selection stage: video or image folder in, <output>/NNNNNN.png + selection.json out.
//
//   FrameSelectionOptions options;  options.num_frames = 30;
//   FrameSelectionSummary summary = SelectFrames("plant.mp4", "myplant/frames", options);
//
// Frames are named by their source index (000123.png = the 124th decoded frame). selection.json
// records the options, every frame's raw and normalised scores, the total, and whether it was
// kept or why it was dropped ("duplicate", "blurred", "nms", "rank", "uniform").
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/frames/frame_selection.h"
#include "core/util/json.h"
#include "core/util/progress.h"

namespace plantnerf::frames {

// What the stage did.
struct FrameSelectionSummary {
  std::string source;              // input path
  std::string source_description;  // e.g. "video cup.mp4 (640x480, 26.8 fps, 217 frames announced)"
  std::string output_dir;          // where the frames and selection.json were written
  std::string strategy;            // "visar" or "uniform"
  int64_t num_decoded = 0;         // frames decoded (the header count can differ)
  int num_requested = 0;           // N
  int num_selected = 0;            // frames written (< N only when too few usable frames)
  int num_duplicates = 0;          // frames dropped as duplicates
  int num_blurred = 0;             // frames dropped as blurred
  bool nms_relaxed = false;        // NMS had to be relaxed to reach N
  int max_gap = 0;                 // G of the spacing rule (frames)
  int spacing_added = 0;           // frames kept to close gaps wider than G
  int widest_gap = 0;              // widest gap between neighbouring selected frames (frames)
  int width = 0;                   // frame size
  int height = 0;
  double decode_seconds = 0.0;  // decoding (first pass)
  double score_seconds = 0.0;   // scoring
  double write_seconds = 0.0;   // second decode pass + writing the frames and selection.json
  double total_seconds = 0.0;   // wall time
  double scoring_frames_per_second = 0.0;  // decoded and scored frames per second, first pass
  int num_threads = 1;                     // scoring threads
  std::vector<int64_t> selected;           // source indices of the written frames, ascending
  std::string message;                     // empty, or a warning (e.g. fewer frames than asked for)

  // The summary as JSON (--json, project.json).
  Json ToJson() const;
  // A few human-readable lines for the CLI.
  std::string BriefReport() const;
};

// File name of the frame with source index `index`: "000123.png" (format "png" or "jpg").
std::string FrameFileName(int64_t index, const std::string& format);

// Runs the stage. Validates `options` (UserError on invalid options), decodes and scores every
// frame of `input` with a progress bar (or `progress` callback), selects, writes the kept frames
// and selection.json atomically into `output_dir` (created if needed; frame images of an earlier
// run that are not selected now are removed). Throws UserError for unreadable input, N larger
// than the number of decoded frames, or fewer than 3 usable frames.
FrameSelectionSummary SelectFrames(const std::filesystem::path& input,
                                   const std::filesystem::path& output_dir,
                                   const FrameSelectionOptions& options,
                                   ProgressCallback progress = nullptr);

}  // namespace plantnerf::frames
