#include "core/pipeline/masks_stage.h"

#include "core/io/dataset.h"
#include "core/project/layout.h"

namespace plantnerf::pipeline {
namespace fs = std::filesystem;

Json MasksStageOptions::ToJson() const {
  return {{"input", input.empty() ? std::string() : fs::absolute(input).lexically_normal().string()},
          {"masks", masks.ToJson()}};
}

masks::MaskSetSummary RunMasksStage(const fs::path& project, const MasksStageOptions& options,
                                    const StageContext& context) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("masks", error);
  const project::ProjectPaths paths =
      project::ResolveProject(options.input.empty() ? project : options.input, project);
  const project::ProjectLayout& layout = paths.layout;
  const Dataset dataset = LoadDataset(paths.dataset);
  const masks::MaskFileFn mask_file = [&layout](const std::string& stem) {
    return layout.MaskFile(stem);
  };
  const masks::MaskSet set =
      masks::ComputeMasks(dataset, options.masks,
                          masks::OwnMaskFiles(layout.MasksIndexFile(), mask_file),
                          context.num_threads);
  masks::WriteMaskSet(set, mask_file, layout.MasksIndexFile());
  return set.summary;
}

StageSpec MakeMasksStage(const fs::path& project, const MasksStageOptions& options) {
  const project::ProjectLayout layout(project);
  std::vector<fs::path> inputs = {options.input.empty() ? layout.PosesDir() : options.input};
  if (!options.masks.masks_dir.empty()) inputs.push_back(options.masks.masks_dir);
  return MakeStage("masks", options, inputs, {layout.MasksIndexFile()},
                   [project, options](const StageContext& context) {
                     return RunMasksStage(project, options, context);
                   });
}

}  // namespace plantnerf::pipeline
