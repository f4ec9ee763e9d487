// `plantnerf pose <project> [--from <dataset>] [--matcher sequential|exhaustive] [--timeout 3600]`:
// camera poses for a project's frames — imported when known, else COLMAP (core/io/colmap_runner).
#include <string>

#include "app/plantnerf/command.h"
#include "app/plantnerf/option_flags.h"
#include "core/io/colmap_runner.h"
#include "core/util/check.h"

namespace plantnerf {
namespace {

cli::CommandRunner SetupPose(CLI::App* app, const cli::GlobalFlags& flags) {
  struct Args {
    std::string project;
    Json pose = Json::object();    // PoseStageOptions fields given as flags
    Json colmap = Json::object();  // ColmapRunnerOptions fields given as flags
  };
  auto args = std::make_shared<Args>();
  app->add_option("project", args->project,
                  "Plant project folder (frames in <project>/frames or <project>/images)")
      ->required();
  cli::AddTableFlags(app, PoseStageOptions::Table(), &args->pose);
  cli::AddTableFlags(app, ColmapRunnerOptions::Table(), &args->colmap);

  return [args, &flags]() {
    PoseStageOptions options;
    PoseStageOptions::Table().UpdateFromJson(&options, args->pose, "pose", "pose option");
    options.colmap.UpdateFromJson(args->colmap, "pose");
    options.colmap.num_threads = flags.threads;
    std::string error;
    if (!options.IsValid(&error)) throw UserError("pose", error);
    const PoseStageSummary summary = EstimateProjectPoses(args->project, options);
    cli::PrintSummary(flags, summary.ToJson(), summary.BriefReport());
    return static_cast<int>(kExitOk);
  };
}

}  // namespace
}  // namespace plantnerf

PLANTNERF_REGISTER_COMMAND(pose, "pose",
                           "Camera poses for a project: import known poses or run COLMAP headless",
                           plantnerf::SetupPose);
