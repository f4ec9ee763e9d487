// The guidance stage (paper §6.4): re-capture guidance from a trained
// project's model. Renders U_ep, U_al and the coverage angle (against the dataset's cameras,
// guidance/view_coverage.h) from a virtual camera per direction bin, ranks the bins by the
// coverage angle by default (options.guidance.rank_by) and writes
// <project>/guidance.json and <project>/guidance.png. `plantnerf guide` is a thin wrapper.
#pragma once

#include <filesystem>
#include <string>

#include "core/guidance/field_view_uncertainty.h"
#include "core/guidance/guidance.h"
#include "core/util/json.h"

namespace plantnerf {
class ThreadPool;
}

namespace plantnerf::pipeline {

// Options of the guidance stage (the flags of `plantnerf guide`).
struct GuideStageOptions {
  std::string checkpoint;              // checkpoint file; empty: <project>/model/checkpoint.bin
  guidance::GuidanceOptions guidance;  // bins, virtual camera, advice thresholds
  guidance::FieldViewOptions view;     // MC-dropout passes and plant-pixel opacity
  guidance::CoverageOptions coverage;  // coverage angle: training depth maps, visibility test
  // Validates the options; writes what is wrong to `error` (may be null).
  bool IsValid(std::string* error = nullptr) const;
  // The options as JSON.
  Json ToJson() const;
};

// What the guidance stage did.
struct GuideStageSummary {
  guidance::Guidance guidance;       // bins, ranking, message
  guidance::GuidanceScene scene;     // plant centre, up axis, training cameras
  std::filesystem::path json_path;   // <project>/guidance.json
  std::filesystem::path map_path;    // <project>/guidance.png
  Json report;                       // guidance.json content
  std::string message;               // lines for the CLI / GUI (top recommendations)
  // guidance.json content (the report).
  Json ToJson() const;
};

// Runs the stage on `project` (needs model/checkpoint.bin or options.checkpoint, and the dataset
// it names). `pool` may be null. Throws UserError for invalid options or inputs.
GuideStageSummary RunGuideStage(const std::filesystem::path& project, const GuideStageOptions& options,
                                ThreadPool* pool);

}  // namespace plantnerf::pipeline
