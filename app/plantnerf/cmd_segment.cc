// `plantnerf segment <project|dataset> [-o PROJECT] [--segmentation auto|given|none] [--masks DIR]
//  [--segmentation-method best|exg|exg_exr|border]`: one plant mask per posed frame into
// <project>/masks/<frame stem>.png (255 = plant) and masks/masks.json — the given masks where the
// dataset has them (masks/ beside the images, RGBA alpha, transforms.json mask_path, ROMI mask
// filesets), automatic segmentation for the rest. The work is pipeline::RunMasksStage, as in
// `plantnerf run`.
#include <filesystem>
#include <string>

#include "app/plantnerf/command.h"
#include "app/plantnerf/option_flags.h"
#include "core/masks/mask_options.h"
#include "core/pipeline/masks_stage.h"
#include "core/project/layout.h"

namespace plantnerf::cli {
namespace {

struct SegmentArgs {
  std::string input;
  std::string output;
  Json masks = Json::object();  // flags made from masks::MaskOptions::Table()
};

CommandRunner SetupSegment(CLI::App* app, const GlobalFlags& flags) {
  auto args = std::make_shared<SegmentArgs>();
  app->add_option("input", args->input,
                  "Project folder (with poses/) or a dataset (transforms.json, COLMAP model, ROMI scan)")
      ->required();
  app->add_option("-o,--output", args->output,
                  "Project folder for masks/ (default: the project, or the dataset's folder)");
  AddTableFlags(app, masks::MaskOptions::Table(), &args->masks);
  return [args, &flags]() {
    namespace fs = std::filesystem;
    pipeline::MasksStageOptions options;
    options.input = args->input;
    options.masks.UpdateFromJson(args->masks, "segment");
    const fs::path project = args->output.empty()
                                 ? plantnerf::project::ResolveProject(args->input, "").project
                                 : fs::path(args->output);
    pipeline::StageContext context;
    context.num_threads = flags.threads;
    const masks::MaskSetSummary summary = pipeline::RunMasksStage(project, options, context);
    Json j = summary.ToJson();
    j["project"] = project.string();
    PrintSummary(flags, j, summary.BriefReport() + "\nproject: " + project.string());
    return static_cast<int>(kExitOk);
  };
}

}  // namespace

PLANTNERF_REGISTER_COMMAND(segment, "segment",
                           "Plant masks of a project's frames: given masks, else automatic "
                           "segmentation (colour index / border model + Otsu)",
                           SetupSegment);

}  // namespace plantnerf::cli
