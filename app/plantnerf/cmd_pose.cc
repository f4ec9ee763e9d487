// `plantnerf pose <project> [--from <dataset>] [--matcher sequential|exhaustive] [--timeout 3600]`:
// camera poses for a project's frames — imported when known, else COLMAP (core/io/colmap_runner).
#include <string>

#include "app/plantnerf/command.h"
#include "core/io/colmap_runner.h"
#include "core/util/check.h"

namespace plantnerf {
namespace {

cli::CommandRunner SetupPose(CLI::App* app, const cli::GlobalFlags& flags) {
  struct Args {
    std::string project;
    std::string from;
    bool force_colmap = false;
    ColmapRunnerOptions colmap;
    bool no_fallback = false;
    bool register_remaining = false;
    int bridge = PoseStageOptions{}.bridge_frames_per_gap;
  };
  auto args = std::make_shared<Args>();
  app->add_option("project", args->project,
                  "Plant project folder (frames in <project>/frames or <project>/images)")
      ->required();
  app->add_option("--from", args->from,
                  "Import known poses from this dataset (transforms.json, COLMAP model, ROMI scan) "
                  "instead of running COLMAP");
  app->add_flag("--force-colmap", args->force_colmap,
                "Run COLMAP even when the project folder holds known poses");
  app->add_option("--colmap", args->colmap.colmap_binary, "COLMAP executable (name or path)")
      ->capture_default_str();
  app->add_option("--matcher", args->colmap.matcher, "First matcher: sequential or exhaustive")
      ->capture_default_str();
  app->add_flag("--no-exhaustive-fallback", args->no_fallback,
                "Do not retry with exhaustive matching when the first run fails");
  app->add_option("--max-image-size", args->colmap.max_image_size,
                  "Longer side SIFT sees (pixels; poses stay in full resolution)")
      ->capture_default_str();
  app->add_option("--bridge", args->bridge,
                  "Video frames from each gap between selected frames that join COLMAP (not the "
                  "posed frames); 0 = none")
      ->capture_default_str();
  app->add_flag("--register-remaining", args->register_remaining,
                "Run COLMAP's image_registrator for frames the mapper left out");
  app->add_option("--overlap", args->colmap.sequential_overlap,
                  "Sequential matching: frames each frame is matched with")
      ->capture_default_str();
  app->add_option("--max-features", args->colmap.max_num_features, "SIFT features per image")
      ->capture_default_str();
  app->add_option("--sift-peak-threshold", args->colmap.sift_peak_threshold,
                  "SIFT detection threshold (lower = more features)")
      ->capture_default_str();
  app->add_option("--timeout", args->colmap.timeout_s, "Wall-clock limit for COLMAP, seconds")
      ->capture_default_str();
  app->add_option("--max-reprojection-error", args->colmap.max_mean_reprojection_error_px,
                  "Fail (or retry) above this mean reprojection error, pixels")
      ->capture_default_str();

  return [args, &flags]() {
    PoseStageOptions options;
    options.colmap = args->colmap;
    options.colmap.exhaustive_fallback = !args->no_fallback;
    options.colmap.register_remaining = args->register_remaining;
    options.bridge_frames_per_gap = args->bridge;
    options.colmap.num_threads = flags.threads;
    options.known_poses = args->from;
    options.force_colmap = args->force_colmap;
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
