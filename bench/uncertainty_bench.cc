// MC-Dropout uncertainty benchmark driver (issue 6, acceptance 2–4). Subcommands:
//   bench_uncertainty train <plant> [--budget 90] [--iters N] [--batch R] [--dropout p]
//                           [--model-dir model] [--threads 2] [--quick]
//       --quick: occupancy pruning after 4 updates every 8 steps and a 2× march step (for the
//       loaded 2-core machine; see docs/results.md).
//       trains the fast preset on <plant> (a synth plant folder with transforms.json), optionally
//       with another dropout p (the p sweep needs retraining), into <plant>/<model-dir>/.
//   bench_uncertainty maps <plant> [--K 20] [--model-dir model] [--maps-dir maps] [--no-images]
//       K-pass MC-Dropout maps of the held-out views + <plant>/<maps-dir>/residuals.bin.
//   bench_uncertainty residuals <plant> [--K 20] [--rays 2048] [--model-dir model] [--maps-dir maps]
//       the residual file from a fixed random subset of held-out rays (the benchmark's default:
//       full-view maps cost too much on the loaded machine) + residuals.json (PSNR, mean U's).
//   bench_uncertainty timing <plant> [--size 400] [--K 20] [--repeats 3] [--model-dir model] [--generic]
//       times the K-pass render of one size×size view (shared-encoding path, with --generic also the
//       K × RenderRays path) and the deterministic single pass: median wall and process-CPU
//       seconds of the repeats, as JSON.
//   bench_uncertainty evaluate --cal <plants…> --test <plants…> [--maps-dir maps] [--alpha …]
//       every calibration method of core/conformal on those residual files, as JSON on stdout.
// The whole benchmark is bench/calibration_benchmark.sh.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "core/conformal/evaluate.h"
#include "core/conformal/residual_file.h"
#include "core/geometry/ray.h"
#include "core/io/dataset.h"
#include "core/model/checkpoint.h"
#include "core/model/model_loading.h"
#include "core/train/presets.h"
#include "core/train/losses.h"
#include "core/project/layout.h"
#include "core/project/project_files.h"
#include "core/train/trainer.h"
#include "core/uncertainty/maps.h"
#include "core/uncertainty/mc_dropout.h"
#include "core/util/check.h"
#include "core/util/json.h"
#include "core/util/threads.h"

namespace plantnerf {
namespace {

namespace fs = std::filesystem;

struct Args {
  std::string command;
  std::vector<std::string> positional;
  std::vector<std::string> cal, test;
  double budget = 90, dropout = -1;
  int64_t iterations = 0, batch = 0;
  int passes = uncertainty::kDefaultPasses, size = 400, repeats = 3, threads = 2;
  std::string model_dir = "model", maps_dir = "maps";
  std::vector<double> alphas = {0.05, 0.10, 0.15, 0.20};
  bool images = true;
  bool quick = false;
  int64_t rays = 2048;
  bool generic = false;
};

Args Parse(int argc, char** argv) {
  Args a;
  if (argc < 2) throw UserError("bench_uncertainty", "no subcommand", "", "train, maps, residuals, timing or evaluate");
  a.command = argv[1];
  std::vector<std::string>* list = &a.positional;
  for (int i = 2; i < argc; ++i) {
    const std::string s = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw UserError("bench_uncertainty", "missing value after " + s);
      return argv[++i];
    };
    if (s == "--budget") a.budget = std::stod(next());
    else if (s == "--dropout") a.dropout = std::stod(next());
    else if (s == "--iters") a.iterations = std::stoll(next());
    else if (s == "--batch") a.batch = std::stoll(next());
    else if (s == "--K") a.passes = std::stoi(next());
    else if (s == "--size") a.size = std::stoi(next());
    else if (s == "--repeats") a.repeats = std::stoi(next());
    else if (s == "--threads") a.threads = std::stoi(next());
    else if (s == "--model-dir") a.model_dir = next();
    else if (s == "--maps-dir") a.maps_dir = next();
    else if (s == "--no-images") a.images = false;
    else if (s == "--quick") a.quick = true;
    else if (s == "--rays") a.rays = std::stoll(next());
    else if (s == "--generic") a.generic = true;
    else if (s == "--cal") list = &a.cal;
    else if (s == "--test") list = &a.test;
    else if (s == "--alpha") {
      a.alphas.clear();
      std::string v = next();
      for (size_t p = 0; p <= v.size();) {
        const size_t q = std::min(v.find(',', p), v.size());
        a.alphas.push_back(std::stod(v.substr(p, q - p)));
        p = q + 1;
      }
    } else if (s.rfind("--", 0) == 0) throw UserError("bench_uncertainty", "unknown option", s);
    else list->push_back(s);
  }
  return a;
}

int Train(const Args& a) {
  if (a.positional.size() != 1) throw UserError("train", "one plant folder expected");
  const fs::path plant = a.positional[0];
  const project::ProjectPaths paths = project::ResolveProject(plant, plant);
  const Json preset = train::LoadPreset("fast");
  Json overrides = {{"preset", "fast"}, {"time_budget_s", a.budget}, {"threads", a.threads}};
  if (a.iterations > 0) overrides["iterations"] = a.iterations;
  if (a.batch > 0) overrides["batch_rays"] = a.batch;
  if (a.quick) {
    overrides["occupancy_update_interval"] = 8;
    overrides["mse_warmup_steps"] = 20;  // the NLL (and so β) must train within ~100 steps
  }
  train::TrainOptions options;
  options.UpdateFromJson(preset.value("training", Json::object()), "fast: training");
  options.UpdateFromJson(overrides, "command line");
  model::TrainingDataOptions data_options;
  data_options.bounds_margin = options.bounds_margin;
  for (int c = 0; c < 3; ++c) data_options.background[c] = options.background[c];
  const model::TrainingData data = model::TrainingData::FromDataset(LoadDataset(paths.dataset), data_options);
  Json config = train::ResolveRunConfig(preset, overrides, data);
  config["data"] = model::DataSectionJson(paths.dataset, data_options);
  if (a.dropout >= 0) config["field"]["dropout"] = a.dropout;
  if (a.quick) {
    // Loaded shared machine: prune empty space early (4 grid updates, every 8 steps) and march
    // with twice the preset's step, so that a plant trains in minutes at ~0.5 it/s.
    config["occupancy"]["warmup_updates"] = 4;
    config["sampling"]["step_size"] = 2.0 * config["sampling"].value("step_size", 0.0067658);
  }
  const fs::path model_dir = plant / a.model_dir;
  fs::create_directories(model_dir);
  train::Trainer trainer(config, &data);
  trainer.SetCheckpointPath(project::CheckpointFileIn(model_dir));
  trainer.SetLogPath(model_dir / "train_log.csv");
  project::WriteModelConfig(model_dir, trainer.config());
  const train::TrainSummary summary = trainer.Run();
  Json s = summary.ToJson();
  s["dropout"] = trainer.field().DropoutProbability();
  WriteJsonFile(model_dir / "train_summary.json", s);
  std::cout << summary.BriefReport() << std::endl;
  return 0;
}

struct Loaded {
  model::LoadedModel model;
  std::unique_ptr<model::TrainingData> data;
};

Loaded Load(const fs::path& plant, const std::string& model_dir, ThreadPool* pool) {
  Loaded l;
  l.model = model::ModelFromCheckpoint(model::ReadCheckpoint(project::CheckpointFileIn(plant / model_dir)));
  l.model.field->SetThreadPool(pool);
  if (l.model.coarse_field) l.model.coarse_field->SetThreadPool(pool);
  fs::path dataset;
  model::TrainingDataOptions o = model::DataOptionsFromJson(l.model.config.at("data"), &dataset);
  for (int c = 0; c < 3; ++c) o.background[c] = l.model.background[c];
  l.data = std::make_unique<model::TrainingData>(model::TrainingData::FromDataset(LoadDataset(dataset), o));
  return l;
}

int Maps(const Args& a) {
  if (a.positional.size() != 1) throw UserError("maps", "one plant folder expected");
  const fs::path plant = a.positional[0];
  ThreadPool pool(a.threads);
  Loaded l = Load(plant, a.model_dir, &pool);
  uncertainty::MapsOptions options;
  options.mc.passes = a.passes;
  options.write_images = a.images;
  const auto summary = uncertainty::WriteUncertaintyMaps(l.model, *l.data, l.data->heldout_views(),
                                                         plant / a.maps_dir, options, &pool);
  std::cout << summary.message << std::endl;
  return 0;
}

// A fixed random subset of held-out rays → K-pass MC-Dropout → <plant>/<maps-dir>/residuals.bin.
int Residuals(const Args& a) {
  if (a.positional.size() != 1) throw UserError("residuals", "one plant folder expected");
  const fs::path plant = a.positional[0];
  ThreadPool pool(a.threads);
  Loaded l = Load(plant, a.model_dir, &pool);
  model::RayBatch batch;
  l.data->FixedRays(true, a.rays, 0x7265736964ULL, &batch);
  uncertainty::McDropoutOptions options;
  options.passes = a.passes;
  uncertainty::UncertaintyRays u;
  const auto s = uncertainty::RenderUncertainty(l.model.View(), batch.origins.data(),
                                                batch.directions.data(), batch.size(), options, &u,
                                                &pool);
  fs::create_directories(plant / a.maps_dir);
  conformal::WriteResidualFile(plant / a.maps_dir / "residuals.bin", u.rgb, batch.rgb, u.u_al, u.u_ep);
  double sq = 0, al = 0, ep = 0;
  for (int64_t i = 0; i < 3 * batch.size(); ++i) sq += (u.rgb[i] - batch.rgb[i]) * (u.rgb[i] - batch.rgb[i]);
  for (int64_t i = 0; i < batch.size(); ++i) al += u.u_al[i], ep += u.u_ep[i];
  const double n = std::max<double>(1, batch.size());
  Json j = {{"plant", plant.filename().string()}, {"K", a.passes}, {"rays", batch.size()},
            {"psnr", model::PsnrFromMse(sq / (3 * n))}, {"mean_u_al", al / n}, {"mean_u_ep", ep / n},
            {"samples_per_ray", s.samples / n}, {"seconds", s.seconds}};
  WriteJsonFile(plant / a.maps_dir / "residuals.json", j);
  std::cout << j.dump() << std::endl;
  return 0;
}

// CPU time of the process (all threads), seconds: robust against other load on the machine.
double ProcessCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

int Timing(const Args& a) {
  if (a.positional.size() != 1) throw UserError("timing", "one plant folder expected");
  const fs::path plant = a.positional[0];
  ThreadPool pool(a.threads);
  Loaded l = Load(plant, a.model_dir, &pool);
  // A size×size pinhole view from the first held-out view's pose, same horizontal field of view.
  const int v = l.data->heldout_views().empty() ? 0 : l.data->heldout_views()[0];
  const model::TrainingView& view = l.data->views()[v];
  const double f = view.camera.fx * a.size / view.camera.width;
  const Camera camera = Camera::Pinhole(a.size, a.size, f, f, 0.5 * a.size, 0.5 * a.size);
  const int64_t n = int64_t{a.size} * a.size;
  std::vector<float> o(3 * n), d(3 * n);
  for (int row = 0; row < a.size; ++row) {
    for (int col = 0; col < a.size; ++col) {
      const Ray ray = PixelRay(camera, view.cam_from_world, col + 0.5, row + 0.5);
      const int64_t p = int64_t{row} * a.size + col;
      for (int c = 0; c < 3; ++c) o[3 * p + c] = ray.origin[c], d[3 * p + c] = ray.direction[c];
    }
  }
  const model::ModelView mv = l.model.View();
  Json out = {{"size", a.size}, {"K", a.passes}, {"threads", a.threads}, {"repeats", a.repeats},
              {"dropout_p", l.model.field->DropoutProbability()}};
  std::vector<bool> paths = {true};
  if (a.generic) paths.push_back(false);
  for (bool share : paths) {
    std::vector<double> t, cpu;
    double spr = 0;
    for (int r = 0; r < a.repeats; ++r) {
      uncertainty::McDropoutOptions options;
      options.passes = a.passes;
      options.share_encoding = share;
      uncertainty::UncertaintyRays u;
      const double c0 = ProcessCpuSeconds();
      const auto s = uncertainty::RenderUncertainty(mv, o.data(), d.data(), n, options, &u, &pool);
      cpu.push_back(ProcessCpuSeconds() - c0);
      t.push_back(s.seconds);
      spr = double(s.samples) / n;
    }
    out[share ? "shared_s" : "generic_s"] = Median(t);
    out[share ? "shared_all_s" : "generic_all_s"] = t;
    out[share ? "shared_cpu_s" : "generic_cpu_s"] = Median(cpu);
    out["samples_per_ray"] = spr;
  }
  std::vector<double> t1, c1;
  for (int r = 0; r < a.repeats; ++r) {
    model::RenderResult res;
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = ProcessCpuSeconds();
    model::RenderRays(mv, o.data(), d.data(), n, DropoutMode::Off(), &res, &pool);
    c1.push_back(ProcessCpuSeconds() - c0);
    t1.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  out["single_pass_s"] = Median(t1);
  out["single_pass_cpu_s"] = Median(c1);
  std::cout << out.dump(2) << std::endl;
  return 0;
}

int Evaluate(const Args& a) {
  if (a.cal.empty() || a.test.empty()) throw UserError("evaluate", "--cal and --test plants needed");
  auto read = [&](const std::vector<std::string>& dirs) {
    std::vector<conformal::PlantResiduals> r;
    for (const auto& p : dirs) {
      r.push_back(conformal::ReadResidualFile(fs::path(p) / a.maps_dir / "residuals.bin",
                                              fs::path(p).filename().string()));
    }
    return r;
  };
  conformal::CoverageOptions options;
  options.alphas = a.alphas;
  const auto eval = conformal::EvaluateMethods(read(a.cal), read(a.test), options);
  std::cout << conformal::EvaluationToJson(eval).dump(1) << std::endl;
  return 0;
}

}  // namespace
}  // namespace plantnerf

int main(int argc, char** argv) {
  try {
    const plantnerf::Args a = plantnerf::Parse(argc, argv);
    if (a.command == "train") return plantnerf::Train(a);
    if (a.command == "maps") return plantnerf::Maps(a);
    if (a.command == "residuals") return plantnerf::Residuals(a);
    if (a.command == "timing") return plantnerf::Timing(a);
    if (a.command == "evaluate") return plantnerf::Evaluate(a);
    throw plantnerf::UserError("bench_uncertainty", "unknown subcommand", a.command,
                               "train, maps, residuals, timing or evaluate");
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << std::endl;
    return 2;
  }
}
