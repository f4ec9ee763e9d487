// `plantnerf info <dataset>`: what a dataset holds (frames, cameras, intrinsics, bounds, format,
// units) and how the cameras are arranged (look-at point, orbit radius).
#include <string>

#include "app/plantnerf/command.h"
#include "core/io/dataset.h"
#include "core/io/dataset_summary.h"

namespace plantnerf::cli {
namespace {

CommandRunner SetupInfo(CLI::App* app, const GlobalFlags& flags) {
  struct Args {
    std::string dataset;
    bool no_image_check = false;
    bool check_all_images = false;
    std::string image_dir;
    std::string channel = "rgb";
  };
  auto args = std::make_shared<Args>();
  app->add_option("dataset", args->dataset,
                  "transforms.json (or a folder with one), a COLMAP model folder (or a folder "
                  "with sparse/0), or a ROMI scan folder")
      ->required();
  app->add_flag("--no-image-check", args->no_image_check,
                "Do not check that the image files exist and match the cameras");
  app->add_flag("--check-all-images", args->check_all_images,
                "Check every image's size against its camera (default: the first only)");
  app->add_option("--image-dir", args->image_dir, "COLMAP: the folder image names are relative to");
  app->add_option("--channel", args->channel, "ROMI: the channel whose images are the frames")
      ->capture_default_str();
  return [args, &flags]() {
    LoadDatasetOptions options;
    options.check_images_exist = !args->no_image_check;
    options.check_image_size = !args->no_image_check;
    options.check_all_image_sizes = args->check_all_images;
    options.image_dir = args->image_dir;
    options.romi_channel = args->channel;
    const Dataset dataset = LoadDataset(args->dataset, options);
    const DatasetSummary summary = SummarizeDataset(dataset);
    PrintSummary(flags, DatasetSummaryJson(summary), DatasetSummaryText(summary));
    return static_cast<int>(kExitOk);
  };
}

}  // namespace

PLANTNERF_REGISTER_COMMAND(info, "info", "Describe a dataset: frames, cameras, bounds, format",
                           SetupInfo);

}  // namespace plantnerf::cli
