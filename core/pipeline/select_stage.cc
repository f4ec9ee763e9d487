#include "core/pipeline/select_stage.h"

namespace plantnerf::pipeline {

bool SelectStageOptions::IsValid(std::string* error) const {
  if (input.empty()) {
    if (error) *error = "no input video or image folder";
    return false;
  }
  return frames.IsValid(error);
}

Json SelectStageOptions::ToJson() const {
  return {{"input", std::filesystem::absolute(input).lexically_normal().string()},
          {"frames", frames.ToJson()}};
}

std::filesystem::path FramesDir(const std::filesystem::path& project) { return project / "frames"; }

frames::FrameSelectionSummary RunSelectStage(const std::filesystem::path& project,
                                             const SelectStageOptions& options,
                                             const StageContext& context) {
  frames::FrameSelectionOptions frame_options = options.frames;
  frame_options.num_threads = context.num_threads;
  return frames::SelectFrames(options.input, FramesDir(project), frame_options, context.progress);
}

}  // namespace plantnerf::pipeline
