// `plantnerf guide <project> [--azimuth-bins 12] [--elevation-bins 3] [--size 32] [--passes 8]
// [--rank-by coverage|mc] [--film-more-deg 20]`: re-capture guidance from a trained model. A thin
// wrapper around pipeline::RunGuideStage (core/pipeline/guide_stage.h), which renders U_ep, U_al
// and the coverage angle from a virtual camera per direction bin and writes
// <project>/guidance.json and <project>/guidance.png.
#include <filesystem>

#include "app/plantnerf/command.h"
#include "core/pipeline/guide_stage.h"
#include "core/util/threads.h"

namespace plantnerf::cli {
namespace {

struct GuideArgs {
  std::string project;
  std::string rank_by = "coverage";  // guidance::EpistemicScoreName
  pipeline::GuideStageOptions options;
};

int RunGuide(GuideArgs args, const GlobalFlags& flags) {
  args.options.guidance.rank_by = guidance::EpistemicScoreFromName(args.rank_by);
  std::string error;
  if (!args.options.IsValid(&error)) throw UserError("guide", error);
  ThreadPool pool(flags.threads);
  const pipeline::GuideStageSummary summary =
      pipeline::RunGuideStage(std::filesystem::path(args.project), args.options, &pool);
  PrintSummary(flags, summary.ToJson(), summary.message);
  return kExitOk;
}

CommandRunner SetupGuide(CLI::App* app, const GlobalFlags& flags) {
  auto args = std::make_shared<GuideArgs>();
  pipeline::GuideStageOptions& o = args->options;
  app->add_option("project", args->project, "Project folder with a trained model (plantnerf train)")->required();
  app->add_option("--azimuth-bins", o.guidance.azimuth_bins, "Direction bins around the plant")->capture_default_str()
      ->check(IntegerIn(1, 360));
  app->add_option("--elevation-bins", o.guidance.elevation_bins, "Direction bins in elevation")->capture_default_str()
      ->check(IntegerIn(1, 90));
  app->add_option("--size", o.guidance.image_size, "Virtual view size in pixels")->capture_default_str()
      ->check(IntegerIn(8, 2048));
  app->add_option("--passes", o.view.mc_passes, "MC-dropout passes per view")->capture_default_str()
      ->check(IntegerIn(1, 256));
  app->add_option("--top", o.guidance.top_k, "Recommendations listed")->capture_default_str()
      ->check(IntegerIn(1, 1000));
  app->add_option("--checkpoint", o.checkpoint, "Checkpoint file (default: the project's model)");
  app->add_option("--rank-by", args->rank_by,
                  "Epistemic ranking: coverage (angle to the nearest camera that saw the surface) or mc (MC-Dropout U_ep)")
      ->capture_default_str();
  app->add_option("--film-more-deg", o.guidance.coverage_film_more_deg,
                  "Coverage ranking: advise filming more only above this coverage angle (degrees) and 1.5x the median")->capture_default_str();
  return [args, &flags]() { return RunGuide(*args, flags); };
}

}  // namespace

PLANTNERF_REGISTER_COMMAND(guide, "guide", "Re-capture guidance: where to film again, and why",
                           SetupGuide);

}  // namespace plantnerf::cli
