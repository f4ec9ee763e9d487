// `plantnerf select <video|folder> -n 30 -o <project>/frames [--strategy visar|uniform]
//  [--omega 5] [--weights 0.4,0.3,0.3]`: VISAR frame selection (core/frames).
#include <sstream>
#include <string>
#include <vector>

#include "app/plantnerf/command.h"
#include "core/frames/select_frames.h"
#include "core/util/check.h"

namespace plantnerf {
namespace {

// Parses "a,b,c" into three weights; throws UserError naming --weights otherwise.
std::array<double, 3> ParseWeights(const std::string& text) {
  std::array<double, 3> weights{};
  std::stringstream stream(text);
  std::string item;
  int count = 0;
  while (std::getline(stream, item, ',')) {
    if (count >= 3) break;
    try {
      size_t used = 0;
      weights[count] = std::stod(item, &used);
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw UserError("--weights", "not a number", "\"" + item + "\"",
                      "three comma-separated numbers, e.g. 0.4,0.3,0.3");
    }
    ++count;
  }
  if (count != 3 || std::getline(stream, item, ',')) {
    throw UserError("--weights", "expected three weights (sharpness, motion, coverage)",
                    "\"" + text + "\"", "e.g. 0.4,0.3,0.3");
  }
  return weights;
}

cli::CommandRunner SetupSelect(CLI::App* app, const cli::GlobalFlags& flags) {
  struct Args {
    std::string input;
    std::string output;
    int num_frames = frames::FrameSelectionOptions{}.num_frames;
    std::string strategy = "visar";
    int omega = frames::FrameSelectionOptions{}.nms_window;
    int max_gap = frames::FrameSelectionOptions{}.max_gap;
    std::string weights = "0.4,0.3,0.3";
    std::string normalization = "robust_minmax";
    double blur_ratio = frames::FrameSelectionOptions{}.blur_ratio;
    std::string format = "png";
  };
  auto args = std::make_shared<Args>();
  app->add_option("input", args->input, "Video file (mp4, avi, mov) or folder of images")
      ->required();
  app->add_option("-n,--num-frames", args->num_frames, "Frames to keep (N >= 3)")
      ->capture_default_str()
      ->check(cli::IntegerIn(3, 100000));
  app->add_option("-o,--output", args->output,
                  "Output folder for the frames and selection.json (e.g. myplant/frames)")
      ->required();
  app->add_option("--strategy", args->strategy, "visar (scores + NMS) or uniform (evenly spaced)")
      ->capture_default_str();
  app->add_option("--omega", args->omega, "Temporal NMS window: kept frames are >= omega apart")
      ->capture_default_str();
  app->add_option("--max-gap", args->max_gap,
                  "Neighbouring kept frames at most this many frames apart (0: automatic, "
                  "ceil(1.5 x frames / N))")
      ->capture_default_str();
  app->add_option("--weights", args->weights, "Weights of sharpness, motion, coverage")
      ->capture_default_str();
  app->add_option("--normalization", args->normalization,
                  "Score normalisation over the video: robust_minmax or rank")
      ->capture_default_str();
  app->add_option("--blur-ratio", args->blur_ratio,
                  "Drop frames less sharp than this fraction of the local median (0 = off)")
      ->capture_default_str();
  app->add_option("--format", args->format, "Image format of the written frames: png or jpg")
      ->capture_default_str();

  return [args, &flags]() {
    frames::FrameSelectionOptions options;
    options.num_frames = args->num_frames;
    options.strategy = frames::ParseStrategy(args->strategy, "--strategy");
    options.nms_window = args->omega;
    options.max_gap = args->max_gap;
    options.weights = ParseWeights(args->weights);
    options.normalization = frames::ParseNormalization(args->normalization, "--normalization");
    options.blur_ratio = args->blur_ratio;
    options.image_format = args->format;
    options.num_threads = flags.threads;
    std::string error;
    if (!options.IsValid(&error)) throw UserError("select", error);
    const frames::FrameSelectionSummary summary =
        frames::SelectFrames(args->input, args->output, options);
    cli::PrintSummary(flags, summary.ToJson(), summary.BriefReport());
    return static_cast<int>(kExitOk);
  };
}

}  // namespace
}  // namespace plantnerf

PLANTNERF_REGISTER_COMMAND(select, "select",
                           "Select the N most informative frames of a video (VISAR)",
                           plantnerf::SetupSelect);
