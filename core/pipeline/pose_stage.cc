#include "core/pipeline/pose_stage.h"

namespace plantnerf::pipeline {
namespace fs = std::filesystem;

Json PoseStageOptionsJson(const PoseStageOptions& options) {
  ColmapRunnerOptions colmap = options.colmap;
  colmap.num_threads = 0;
  return {{"colmap", colmap.ToJson()},
          {"known_poses", options.known_poses.empty()
                              ? std::string()
                              : fs::absolute(options.known_poses).lexically_normal().string()},
          {"match_selected_frames", options.match_selected_frames},
          {"force_colmap", options.force_colmap},
          {"bridge_frames_per_gap", options.bridge_frames_per_gap}};
}

fs::path PosesFile(const fs::path& project) { return project / "poses" / "transforms.json"; }

namespace {
// Adapts PoseStageOptions (core/io, no ToJson member) to MakeStage.
struct PoseOptionsView {
  const PoseStageOptions& options;
  bool IsValid(std::string* error) const { return options.IsValid(error); }
  Json ToJson() const { return PoseStageOptionsJson(options); }
};
}  // namespace

StageSpec MakePoseStage(const fs::path& project, const PoseStageOptions& options) {
  std::vector<fs::path> inputs = {project / "frames"};
  if (!options.known_poses.empty()) inputs.push_back(options.known_poses);
  return MakeStage("pose", PoseOptionsView{options}, inputs, {PosesFile(project)},
                   [project, options](const StageContext& context) {
                     PoseStageOptions run = options;
                     run.colmap.num_threads = context.num_threads;
                     return EstimateProjectPoses(project, run, context.progress);
                   });
}

}  // namespace plantnerf::pipeline
