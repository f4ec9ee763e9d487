// The masks stage: one plant mask per posed frame (core/masks) into <project>/masks/<stem>.png
// (8-bit, 255 = plant) and <project>/masks/masks.json (segmentation, source, method and plant
// fraction of every frame). `plantnerf segment`, `plantnerf train --segmentation …` and the
// pipeline (between pose and train) all call RunMasksStage.
#pragma once

#include <filesystem>

#include "core/masks/frame_masks.h"
#include "core/masks/mask_options.h"
#include "core/pipeline/stage.h"

namespace plantnerf::pipeline {

// Options of the masks stage.
struct MasksStageOptions {
  // The posed frames: a project folder (poses/transforms.json), a dataset, or empty: the project.
  std::filesystem::path input;
  masks::MaskOptions masks;  // where masks come from and the automatic method (mask_options.h)

  // The mask options' rules.
  bool IsValid(std::string* error) const { return masks.IsValid(error); }
  // {"input": absolute path or "", "masks": MaskOptions::ToJson()}, for project.json and resume.
  Json ToJson() const;
};

// Loads the posed frames of `project` / options.input (project::ResolveProject), computes their
// masks and writes them into `project`'s masks folder (or only the index, segmentation "none").
// Throws UserError for a bad dataset or bad masks (masks/ is then left as it was).
masks::MaskSetSummary RunMasksStage(const std::filesystem::path& project,
                                    const MasksStageOptions& options, const StageContext& context);

// The masks stage as the runner sees it: reads the posed frames, writes masks/masks.json.
StageSpec MakeMasksStage(const std::filesystem::path& project, const MasksStageOptions& options);

}  // namespace plantnerf::pipeline
