// The pose stage: camera poses of <project>/frames — imported from a dataset with known poses
// (`--poses-from`) or estimated by COLMAP (core/io/colmap_runner.h) — into
// <project>/poses/transforms.json. `plantnerf pose` and the pipeline both call
// EstimateProjectPoses; this file adds what the runner needs (options as JSON, the stage's files).
#pragma once

#include <filesystem>
#include <vector>

#include "core/io/colmap_runner.h"
#include "core/pipeline/stage.h"

namespace plantnerf::pipeline {

// The pose options as JSON (threads excluded), for project.json and the resume check.
Json PoseStageOptionsJson(const PoseStageOptions& options);

// <project>/poses/transforms.json.
std::filesystem::path PosesFile(const std::filesystem::path& project);

// The pose stage as the runner sees it: reads <project>/frames (and the known-poses dataset),
// writes PosesFile(project). Threads come from the context. Throws UserError for invalid options.
StageSpec MakePoseStage(const std::filesystem::path& project, const PoseStageOptions& options);

}  // namespace plantnerf::pipeline
