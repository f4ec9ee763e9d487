// `plantnerf render <project> --view K | --all-test`: renders views of a trained model into
// maps/: <view>_rgb.png (8-bit), <view>_depth.tiff (world units, Σ w·t, 32-bit float),
// <view>_beta.tiff (composited aleatoric variance U_al, 32-bit float), and render.json with the
// PSNR and SSIM (core/eval, 11×11 Gaussian window) of each view against its image, and their
// means over the held-out views. Deterministic (no dropout).
#include <cmath>
#include <filesystem>
#include <limits>
#include <vector>

#include <fmt/format.h>

#include "app/plantnerf/command.h"
#include "core/eval/image_metrics.h"
#include "core/io/dataset.h"
#include "core/io/image.h"
#include "core/model/checkpoint.h"
#include "core/model/model_loading.h"
#include "core/train/losses.h"
#include "core/project/layout.h"
#include "core/project/project_files.h"
#include "core/model/ray_renderer.h"
#include "core/model/training_data.h"
#include "core/uncertainty/maps.h"
#include "core/util/logging.h"
#include "core/util/threads.h"

namespace plantnerf::cli {
namespace {

std::string SafeName(std::string name) {
  const auto dot = name.find_last_of('.');
  if (dot != std::string::npos && name.find('/', dot) == std::string::npos) name.resize(dot);
  for (char& c : name) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_')) c = '_';
  }
  return name;
}

// A --checkpoint of another project renders that project's views: refuse it, naming both
// datasets. (A project without a model or poses of its own takes any checkpoint.)
void RequireSameDataset(const std::filesystem::path& project, const std::filesystem::path& checkpoint,
                        const std::filesystem::path& trained_on) {
  namespace fs = std::filesystem;
  fs::path own;  // the project's own model's dataset, else its poses
  try {
    if (const auto config = project::TryReadModelConfig(project::ProjectLayout(project))) {
      own = config->at("data").at("dataset").get<std::string>();
    } else {
      own = project::ResolveProject(project, fs::path()).dataset;
    }
  } catch (const std::exception&) {
    return;
  }
  std::error_code ec1, ec2;
  const fs::path a = fs::weakly_canonical(own, ec1), b = fs::weakly_canonical(trained_on, ec2);
  if (ec1 || ec2 || a == b) return;
  throw UserError(checkpoint.string(), "the checkpoint was trained on another dataset",
                  trained_on.string(),
                  fmt::format("a checkpoint of this project's dataset {}", own.string()));
}

struct RenderArgs {
  std::string project;
  std::string checkpoint;
  std::string output;
  int view = -1;
  bool all_test = false;
  bool uncertainty = false;                     // --uncertainty: K-pass MC-Dropout maps
  int passes = uncertainty::kDefaultPasses;     // --K
};

int RunRender(const RenderArgs& args, const GlobalFlags& flags) {
  namespace fs = std::filesystem;
  const fs::path project(args.project);
  const fs::path checkpoint_path =
      args.checkpoint.empty() ? project::ProjectLayout(project).CheckpointFile() : fs::path(args.checkpoint);
  const fs::path maps_dir = args.output.empty() ? project / "maps" : fs::path(args.output);
  if (args.view < 0 && !args.all_test) {
    throw UserError("render", "say which views to render", "", "--view K or --all-test");
  }
  ThreadPool pool(flags.threads);
  model::TrainedModel trained = model::LoadTrainedModel(checkpoint_path, &pool);
  model::LoadedModel& model = trained.model;
  if (!args.checkpoint.empty()) RequireSameDataset(project, checkpoint_path, trained.dataset);
  const model::TrainingData data =
      model::TrainingData::FromDataset(LoadDataset(trained.dataset), trained.data_options);
  std::vector<int> views;
  if (args.all_test) {
    views = data.heldout_views();
    if (views.empty()) throw UserError("--all-test", "the model has no held-out views", "", "--view K");
  }
  if (args.view >= 0) {
    if (args.view >= static_cast<int>(data.views().size())) {
      throw UserError("--view", "no such view", std::to_string(args.view),
                      fmt::format("0 … {}", data.views().size() - 1));
    }
    views.push_back(args.view);
  }
  if (args.uncertainty) {  // MC-Dropout maps + residual file (core/uncertainty/maps.h)
    uncertainty::MapsOptions options;
    options.mc.passes = args.passes;
    const uncertainty::MapsSummary summary =
        uncertainty::WriteUncertaintyMaps(model, data, views, maps_dir, options, &pool);
    PrintSummary(flags, summary.ToJson(), summary.message);
    return kExitOk;
  }
  const model::ModelView view_model = model.View();
  Json report = Json::array();
  std::string text;
  std::vector<double> heldout_psnr, heldout_ssim;
  for (int v : views) {
    const model::TrainingView& view = data.views()[v];
    model::RayBatch rays;
    data.ViewRays(v, &rays);
    model::RenderResult r;
    model::ModelView ray_model = view_model;
    ray_model.background_per_ray = rays.background.empty() ? nullptr : rays.background.data();
    model::RenderRays(ray_model, rays.origins.data(), rays.directions.data(), rays.size(),
                      DropoutMode::Off(), &r, &pool);
    const int w = view.camera.width, h = view.camera.height;
    Image rgb(w, h, 3), depth(w, h, 1), beta(w, h, 1);
    double sq = 0;
    for (int64_t p = 0; p < rays.size(); ++p) {
      for (int c = 0; c < 3; ++c) {
        rgb.pixels[3 * p + c] = r.rgb[3 * p + c];
        const double d = static_cast<double>(r.rgb[3 * p + c]) - rays.rgb[3 * p + c];
        sq += d * d;
      }
      depth.pixels[p] = r.depth[p];
      beta.pixels[p] = r.u_al[p];
    }
    const double psnr = model::PsnrFromMse(sq / (3.0 * rays.size()));
    // SSIM needs an 11×11 window inside the image; smaller views report null.
    double ssim = std::numeric_limits<double>::quiet_NaN();
    if (w >= 11 && h >= 11) {
      const size_t n = static_cast<size_t>(w) * h * 3;
      ssim = eval::Ssim({{r.rgb.data(), n}, w, h, 3}, {{rays.rgb.data(), n}, w, h, 3});
    }
    if (view.heldout) heldout_psnr.push_back(psnr), heldout_ssim.push_back(ssim);
    const std::string stem = fmt::format("{:03d}_{}", v, SafeName(view.name));
    SaveImage(maps_dir / (stem + "_rgb.png"), rgb);
    SaveImage(maps_dir / (stem + "_depth.tiff"), depth);
    SaveImage(maps_dir / (stem + "_beta.tiff"), beta);
    report.push_back({{"view", v}, {"name", view.name}, {"heldout", view.heldout}, {"psnr", psnr},
                      {"ssim", std::isfinite(ssim) ? Json(ssim) : Json(nullptr)},
                      {"rgb", (maps_dir / (stem + "_rgb.png")).string()},
                      {"depth", (maps_dir / (stem + "_depth.tiff")).string()},
                      {"beta", (maps_dir / (stem + "_beta.tiff")).string()}});
    text += fmt::format("view {:3d} {:<30} {} PSNR {:.2f} dB SSIM {:.4f} → {}/{}_*\n", v,
                        view.name, view.heldout ? "held-out" : "train   ", psnr, ssim,
                        maps_dir.string(), stem);
  }
  auto mean_or_null = [](const std::vector<double>& xs) {
    double sum = 0;
    int count = 0;
    for (double x : xs) {
      if (std::isfinite(x)) sum += x, ++count;
    }
    return count > 0 ? Json(sum / count) : Json(nullptr);
  };
  const Json heldout_mean = {{"views", heldout_psnr.size()}, {"psnr", mean_or_null(heldout_psnr)},
                             {"ssim", mean_or_null(heldout_ssim)}};
  if (!heldout_psnr.empty()) {
    text += fmt::format("held-out mean over {} view(s): PSNR {:.2f} dB, SSIM {}\n",
                        heldout_psnr.size(), heldout_mean["psnr"].get<double>(),
                        heldout_mean["ssim"].is_null()
                            ? std::string("-")
                            : fmt::format("{:.4f}", heldout_mean["ssim"].get<double>()));
  }
  WriteJsonFile(maps_dir / "render.json",
                Json{{"checkpoint", checkpoint_path.string()}, {"step", model.step},
                     {"views", report}, {"heldout_mean", heldout_mean}});
  PrintSummary(flags, report, text);
  return kExitOk;
}

CommandRunner SetupRender(CLI::App* app, const GlobalFlags& flags) {
  auto args = std::make_shared<RenderArgs>();
  app->add_option("project", args->project, "Project folder with a trained model (plantnerf train)")->required();
  app->add_option("--view", args->view, "Render view K (index over all frames, dataset order)")
      ->check(IntegerIn(0, 1000000));
  app->add_flag("--all-test", args->all_test, "Render every held-out view");
  app->add_option("--checkpoint", args->checkpoint, "Checkpoint file (default: the project's model)");
  app->add_option("-o,--output", args->output, "Folder for the maps (default: <project>/maps)");
  app->add_flag("--uncertainty", args->uncertainty,
                "K-pass MC-Dropout maps (rgb, U_al, U_ep, U_total, depth, opacity as float TIFFs, "
                "heatmap PNGs) and, from held-out views, maps/residuals.bin");
  app->add_option("--K", args->passes, "MC-Dropout passes with --uncertainty (≥ 2)")->capture_default_str()
      ->check(IntegerIn(2, 256));
  return [args, &flags]() { return RunRender(*args, flags); };
}

}  // namespace

PLANTNERF_REGISTER_COMMAND(render, "render", "Render rgb, depth and β maps of a trained model",
                           SetupRender);

}  // namespace plantnerf::cli
