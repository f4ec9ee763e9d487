// The select stage: VISAR frame selection (core/frames) of a video or image folder into
// <project>/frames/ (the frames and selection.json). `plantnerf select` calls frames::SelectFrames
// directly with its own output folder; the pipeline calls it through RunSelectStage.
#pragma once

#include <filesystem>
#include <string>

#include "core/frames/frame_selection.h"
#include "core/frames/select_frames.h"
#include "core/pipeline/stage.h"

namespace plantnerf::pipeline {

// Options of the select stage.
struct SelectStageOptions {
  std::filesystem::path input;            // video file or image folder (required)
  frames::FrameSelectionOptions frames;   // N, strategy, weights, ...; num_threads comes from the context

  // The frame-selection options are valid and `input` is set.
  bool IsValid(std::string* error) const;
  // {"input", "frames": {...}} (threads excluded: they do not change the result).
  Json ToJson() const;
};

// <project>/frames.
std::filesystem::path FramesDir(const std::filesystem::path& project);

// Selects frames of options.input into <project>/frames (threads and progress from `context`).
frames::FrameSelectionSummary RunSelectStage(const std::filesystem::path& project,
                                             const SelectStageOptions& options,
                                             const StageContext& context);

}  // namespace plantnerf::pipeline
