// `plantnerf synth`, `plantnerf synth-batch`, `plantnerf synth-sheet`: procedural plants with
// exact ground truth, filmed by a simulated hand-held camera (core/synth + render/).
//
//   plantnerf synth --species rosette --seed 7 --frames 300 [--width 640 --height 480] -o plant7/
//   plantnerf synth-batch --count 12 --species mixed -o benchmark/
//   plantnerf synth-sheet -o docs/images/species.png
#include <memory>
#include <string>

#include "app/plantnerf/command.h"
#include "core/util/check.h"

#ifdef PLANTNERF_HAVE_RENDER
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/util/file.h"
#include "render/synth_job.h"
#include "render/synth_render.h"
#endif

namespace plantnerf {
namespace {

#ifdef PLANTNERF_HAVE_RENDER

// Command-line options shared by synth and synth-batch, bound to a SynthJobOptions.
struct JobArgs {
  render::SynthJobOptions job;
  int frames = 300;
  int width = 640;
  int height = 480;
  double fps = 30.0;
  std::string backend = "auto";
  bool no_video = false, no_images = false, no_masks = false, depth = false, coverage = false;
  bool no_noise = false, no_blur = false;
  bool no_fruits = false;
  std::string background = "1,1,1";
};

void AddJobOptions(CLI::App* app, JobArgs* a) {
  app->add_option("--frames", a->frames, "Frames to render (T)")->capture_default_str()->check(CLI::Range(1, 100000));
  app->add_option("--width", a->width, "Image width in pixels")->capture_default_str()->check(CLI::Range(8, 8192));
  app->add_option("--height", a->height, "Image height in pixels")->capture_default_str()->check(CLI::Range(8, 8192));
  app->add_option("--fps", a->fps, "Frames per second of the video")->capture_default_str();
  app->add_option("--blur-samples", a->job.render.motion_blur_samples, "Motion-blur sub-frames per frame (1 = none)")->capture_default_str();
  app->add_option("--shutter", a->job.render.shutter, "Exposure time as a fraction of the frame interval")->capture_default_str();
  app->add_option("--noise", a->job.render.noise_std, "Sensor read-noise std in [0, 1] units")->capture_default_str();
  app->add_option("--exposure-variation", a->job.render.exposure_variation, "Amplitude of the exposure drift")->capture_default_str();
  app->add_option("--msaa", a->job.render.raster.msaa_samples, "Antialiasing samples of the colour pass")->capture_default_str();
  app->add_option("--background", a->background, "Background colour r,g,b in [0, 1]")->capture_default_str();
  app->add_option("--pauses", a->job.trajectory.pauses, "Pauses of the hand-held camera")->capture_default_str();
  app->add_option("--turns", a->job.trajectory.turns, "Orbits around the plant over the video")->capture_default_str();
  app->add_option("--elevation", a->job.trajectory.elevation_deg, "Mean camera elevation in degrees")->capture_default_str();
  app->add_flag("--no-noise", a->no_noise, "No sensor noise and no exposure drift");
  app->add_flag("--no-blur", a->no_blur, "No motion blur");
  app->add_flag("--no-fruits", a->no_fruits, "Plants without fruits");
  app->add_flag("--no-video", a->no_video, "Do not write video.mp4");
  app->add_flag("--no-images", a->no_images, "Do not write images/");
  app->add_flag("--no-masks", a->no_masks, "Do not write masks/");
  app->add_flag("--depth", a->depth, "Also write depth/ (uint16 PNG, 0.1 mm units)");
  app->add_flag("--coverage", a->coverage,
                "Also write coverage/: the plant's share of the motion-blur sub-frames per pixel "
                "(255 = all; > 127 is the exact mask of the blurred frame)");
  app->add_option("--gl", a->backend, "OpenGL backend: auto, osmesa, egl, glfw")->capture_default_str();
}

Eigen::Vector3f ParseColor(const std::string& text) {
  Eigen::Vector3f c;
  if (std::sscanf(text.c_str(), "%f,%f,%f", &c.x(), &c.y(), &c.z()) != 3 || !(c.array() >= 0).all() ||
      !(c.array() <= 1).all()) {
    throw UserError("--background", "not a colour", "\"" + text + "\"", "r,g,b in [0, 1], e.g. 1,1,1");
  }
  return c;
}

render::SynthJobOptions ResolveJob(const JobArgs& a) {
  render::SynthJobOptions job = a.job;
  job.trajectory.num_frames = a.frames;
  job.trajectory.width = a.width;
  job.trajectory.height = a.height;
  job.trajectory.fps = a.fps;
  job.render.raster.background = ParseColor(a.background);
  if (a.no_noise) {
    job.render.noise_std = 0;
    job.render.shot_noise = 0;
    job.render.exposure_variation = 0;
  }
  if (a.no_blur) job.render.motion_blur_samples = 1;
  job.plant.fruits = !a.no_fruits;
  job.write_video = !a.no_video;
  job.write_images = !a.no_images;
  job.write_masks = !a.no_masks;
  job.write_depth = a.depth;
  job.write_coverage = a.coverage;
  const auto backend = render::BackendFromName(a.backend);
  if (!backend) throw UserError("--gl", "unknown OpenGL backend", a.backend, "auto, osmesa, egl or glfw");
  job.backend = *backend;
  std::string error;
  if (!job.IsValid(&error)) throw UserError("synth options", error);
  return job;
}

cli::CommandRunner SetupSynth(CLI::App* app, const cli::GlobalFlags& flags) {
  struct Args : JobArgs {
    std::string species = "rosette";
    uint64_t seed = 1;
    std::string output;
  };
  auto args = std::make_shared<Args>();
  app->add_option("--species", args->species, "rosette, strap-leaf or compound-leaf")->capture_default_str();
  app->add_option("--seed", args->seed, "Random seed of the plant (and its video)")->capture_default_str();
  app->add_option("-o,--output", args->output, "Output plant folder")->required();
  AddJobOptions(app, args.get());
  return [args, &flags]() {
    render::SynthJobOptions job = ResolveJob(*args);
    const auto species = synth::SpeciesFromName(args->species);
    if (!species) throw UserError("--species", "unknown species", args->species, "rosette, strap-leaf or compound-leaf");
    job.plant.species = *species;
    job.plant.seed = args->seed;
    const render::SynthSummary summary = render::RunSynthJob(job, args->output);
    cli::PrintSummary(flags, summary.ToJson(), summary.Text());
    return static_cast<int>(kExitOk);
  };
}

cli::CommandRunner SetupSynthBatch(CLI::App* app, const cli::GlobalFlags& flags) {
  struct Args : JobArgs {
    render::SynthBatchOptions batch;
    std::string output;
  };
  auto args = std::make_shared<Args>();
  app->add_option("--count", args->batch.count, "Number of plants")->capture_default_str();
  app->add_option("--species", args->batch.species, "A species, or mixed")->capture_default_str();
  app->add_option("--seed", args->batch.seed, "Base seed (plant i gets a seed derived from it)")->capture_default_str();
  app->add_option("--calibration-fraction", args->batch.calibration_fraction, "Share of calibration plants in the manifest")->capture_default_str();
  app->add_option("-o,--output", args->output, "Output benchmark folder")->required();
  AddJobOptions(app, args.get());
  return [args, &flags]() {
    render::SynthBatchOptions batch = args->batch;
    batch.job = ResolveJob(*args);
    const auto summaries = render::RunSynthBatch(batch, args->output);
    Json j;
    j["output"] = args->output;
    j["manifest"] = (std::filesystem::path(args->output) / "manifest.json").string();
    j["plants"] = Json::array();
    std::string text;
    double seconds = 0;
    for (const auto& s : summaries) {
      j["plants"].push_back(s.ToJson());
      seconds += s.seconds_total;
    }
    text = fmt::format("synth-batch: {} plants in {:.1f} s → {}/manifest.json\n", summaries.size(), seconds, args->output);
    cli::PrintSummary(flags, j, text);
    return static_cast<int>(kExitOk);
  };
}

cli::CommandRunner SetupSynthSheet(CLI::App* app, const cli::GlobalFlags& flags) {
  struct Args {
    std::string output;
    int tile = 320;
    uint64_t seed = 7;
    std::string backend = "auto";
  };
  auto args = std::make_shared<Args>();
  app->add_option("-o,--output", args->output, "Output PNG (e.g. docs/images/species.png)")->required();
  app->add_option("--tile", args->tile, "Tile size in pixels per species")->capture_default_str()->check(CLI::Range(32, 4096));
  app->add_option("--seed", args->seed, "Seed of the plants")->capture_default_str();
  app->add_option("--gl", args->backend, "OpenGL backend: auto, osmesa, egl, glfw")->capture_default_str();
  return [args, &flags]() {
    const auto backend = render::BackendFromName(args->backend);
    if (!backend) throw UserError("--gl", "unknown OpenGL backend", args->backend, "auto, osmesa, egl or glfw");
    render::ContextOptions co;
    co.backend = *backend;
    auto context = render::CreateContext(co);
    std::vector<synth::SynthPlant> plants;
    for (synth::Species s : synth::AllSpecies()) {
      synth::PlantOptions po;
      po.species = s;
      po.seed = args->seed;
      plants.push_back(synth::GeneratePlant(po));
    }
    render::RasterOptions raster;
    raster.msaa_samples = 8;
    int w = 0, h = 0;
    std::vector<uint8_t> rgb = render::RenderContactSheet(context.get(), plants, args->tile, args->tile, raster, &w, &h);
    cv::Mat bgr;
    cv::cvtColor(cv::Mat(h, w, CV_8UC3, rgb.data()), bgr, cv::COLOR_RGB2BGR);
    std::vector<uchar> bytes;
    cv::imencode(".png", bgr, bytes, {cv::IMWRITE_PNG_COMPRESSION, 9});
    WriteFileAtomic(args->output, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
    Json j = {{"output", args->output}, {"width", w}, {"height", h}, {"bytes", bytes.size()}};
    cli::PrintSummary(flags, j, fmt::format("synth-sheet: {}x{} → {} ({} KB)\n", w, h, args->output, bytes.size() / 1024));
    return static_cast<int>(kExitOk);
  };
}

#else  // no render/ in this build

cli::CommandRunner Unavailable(CLI::App* app, const cli::GlobalFlags&) {
  app->allow_extras();
  return []() -> int {
    throw UserError("plantnerf synth", "this build has no OpenGL renderer (render/ was not built)", "",
                    "a build with -DPLANTNERF_BUILD_GUI=ON");
  };
}
cli::CommandRunner SetupSynth(CLI::App* app, const cli::GlobalFlags& f) { return Unavailable(app, f); }
cli::CommandRunner SetupSynthBatch(CLI::App* app, const cli::GlobalFlags& f) { return Unavailable(app, f); }
cli::CommandRunner SetupSynthSheet(CLI::App* app, const cli::GlobalFlags& f) { return Unavailable(app, f); }

#endif

}  // namespace
}  // namespace plantnerf

PLANTNERF_REGISTER_COMMAND(synth, "synth", "Make a procedural plant: video, frames, exact cameras, GT mesh, masks, traits",
                           plantnerf::SetupSynth);
PLANTNERF_REGISTER_COMMAND(synth_batch, "synth-batch", "Make a benchmark of procedural plants with a manifest",
                           plantnerf::SetupSynthBatch);
PLANTNERF_REGISTER_COMMAND(synth_sheet, "synth-sheet", "Render a contact sheet of the species (README figure)",
                           plantnerf::SetupSynthSheet);
