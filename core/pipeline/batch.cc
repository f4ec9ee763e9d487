#include "core/pipeline/batch.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <iostream>
#include <set>

#include <fmt/format.h>

#include "core/conformal/calibration_store.h"
#include "core/conformal/residual_file.h"
#include "core/pipeline/calibration_stage.h"
#include "core/pipeline/stage_runner.h"
#include "core/util/file.h"
#include "core/util/lock_file.h"

namespace plantnerf::pipeline {
namespace fs = std::filesystem;
namespace {

bool IsSafeName(const std::string& name) {
  if (name.empty() || name == "." || name == ".." || name == "calibration") return false;
  return std::all_of(name.begin(), name.end(), [](unsigned char c) {
    return std::isalnum(c) || c == '_' || c == '-' || c == '.';
  });
}

// The batch calibration step's options, in the shape MakeStage wants.
struct BatchCalibrationOptions {
  std::vector<fs::path> plants;            // calibration plant projects
  conformal::CalibrationOptions calibration;

  bool IsValid(std::string* error) const { return calibration.IsValid(error); }
  Json ToJson() const {
    Json list = Json::array();
    for (const auto& p : plants) list.push_back(p.string());
    return {{"plants", list},
            {"epsilon", calibration.epsilon},
            {"uncertainty", std::string(conformal::UncertaintySourceName(calibration.source))},
            {"preset", calibration.preset},
            {"frames_per_plant", calibration.frames_per_plant}};
  }
};

// batch.json's entry of a plant run.
Json PlantEntry(const BatchPlant& plant, const PlantRunSummary& run) {
  Json j = run.ToJson();
  j["role"] = plant.role;
  j["status"] = run.stages.interrupted ? "interrupted" : "done";
  return j;
}

}  // namespace

BatchManifest ReadBatchManifest(const fs::path& path) {
  BatchManifest manifest;
  manifest.path = path;
  const std::string file = path.string();
  manifest.raw = ReadJsonFile(path);
  const Json& raw = manifest.raw;
  if (!raw.is_object()) throw UserError(file, "not a JSON object", DescribeJson(raw), "a batch manifest {\"name\", \"defaults\", \"plants\"}");
  for (const auto& [key, value] : raw.items()) {
    if (key != "name" && key != "defaults" && key != "plants" && key != "description") {
      throw UserError(file, "unknown key \"" + key + "\"", DescribeJson(value), "name, description, defaults, plants");
    }
  }
  manifest.name = JsonGet<std::string>(raw, "name", file, "a string (the batch name)");
  const fs::path base = fs::absolute(path).parent_path();
  RunOptions defaults;
  if (raw.contains("defaults")) defaults.UpdateFromJson(raw["defaults"], file + ": defaults", base);
  const Json plants = JsonGet<Json>(raw, "plants", file, "an array of plants");
  if (!plants.is_array() || plants.empty()) {
    throw UserError(file + ": plants", "not a non-empty array", DescribeJson(plants), "[{\"name\", \"input\", \"role\"}, ...]");
  }
  std::set<std::string> names;
  for (size_t i = 0; i < plants.size(); ++i) {
    const std::string where = fmt::format("{}: plants[{}]", file, i);
    const Json& p = plants[i];
    BatchPlant plant;
    plant.name = JsonGet<std::string>(p, "name", where, "a string (the plant's folder name)");
    if (!IsSafeName(plant.name)) {
      throw UserError(where + ".name", "not a usable folder name", "\"" + plant.name + "\"",
                      "letters, digits, _ - . (and not \"calibration\")");
    }
    if (!names.insert(plant.name).second) {
      throw UserError(where + ".name", "duplicate plant name", "\"" + plant.name + "\"", "unique names");
    }
    plant.role = JsonGet<std::string>(p, "role", where, "\"train\", \"calibration\" or \"test\"");
    if (plant.role != "train" && plant.role != "calibration" && plant.role != "test") {
      throw UserError(where + ".role", "unknown role", "\"" + plant.role + "\"", "train, calibration or test");
    }
    if (!p.contains("input")) throw UserError(where, "missing key \"input\"", "", "a video, image folder or dataset path");
    Json overrides = p;
    overrides.erase("name");
    overrides.erase("role");
    plant.options = defaults;
    plant.options.UpdateFromJson(overrides, where, base);
    std::string error;
    if (!plant.options.IsValid(&error)) throw UserError(where, error);
    try {
      DetectInputKind(plant.options.input);
    } catch (const UserError& e) {
      throw UserError(where + ".input", e.what());
    }
    manifest.plants.push_back(std::move(plant));
  }
  return manifest;
}

Json BatchSummary::ToJson() const {
  Json list = Json::array();
  for (const auto& p : plants) list.push_back(p.ToJson());
  return {{"batch", batch_dir.string()}, {"plants", list}, {"calibration", calibration},
          {"interrupted", interrupted}, {"wall_s", wall_s}};
}

std::string BatchSummary::TimeTable() const {
  std::string text;
  for (const auto& p : plants) {
    text += fmt::format("== {}\n{}\n", p.project.filename().string(), p.stages.TimeTable());
  }
  text += fmt::format("batch calibration: {}\nbatch total {:.1f} s{}", calibration, wall_s,
                      interrupted ? " (interrupted)" : "");
  return text;
}

BatchSummary RunBatch(const BatchManifest& manifest, const fs::path& batch_dir_in, bool force,
                      const StageContext& context, bool print) {
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path batch_dir =
      batch_dir_in.empty() ? fs::absolute(manifest.path).parent_path() : batch_dir_in;
  const DirectoryLock lock(batch_dir, "batch");
  const fs::path manifest_copy = batch_dir / "manifest.json";
  std::error_code ec;
  if (!fs::equivalent(manifest.path, manifest_copy, ec)) WriteJsonFile(manifest_copy, manifest.raw);
  RecordFile record(batch_dir / "batch.json");
  record.json()["format"] = "plantnerf batch 1";
  record.json()["name"] = manifest.name;
  if (!record.json().contains("plants") || !record.json()["plants"].is_object()) {
    record.json()["plants"] = Json::object();
  }
  record.json()["status"] = "running";
  record.Save();

  BatchSummary summary;
  summary.batch_dir = batch_dir;
  const fs::path store = batch_dir / "calibration";
  std::vector<fs::path> calibration_plants;
  for (const auto& plant : manifest.plants) {
    if (plant.role == "calibration") calibration_plants.push_back(batch_dir / plant.name);
  }
  const auto finish = [&](const char* status) {
    summary.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    record.json()["status"] = status;
    record.json()["wall_s"] = summary.wall_s;
    record.Save();
    return summary;
  };
  const auto run_plant = [&](const BatchPlant& plant, RunOptions options) {
    options.force = force;
    PlantRunSummary run;
    try {
      run = RunPlant(batch_dir / plant.name, options, context, print, plant.name);
    } catch (const UserError& e) {
      // batch.json must not go on saying "running"; the message names the manifest and plant.
      const std::string where = fmt::format("{}: plant \"{}\"", manifest.path.string(), plant.name);
      record.json()["status"] = "failed";
      record.json()["message"] = where + ": " + e.what();
      record.Save();
      throw UserError(where, e.what());
    }
    record.json()["plants"][plant.name] = PlantEntry(plant, run);
    record.Save();
    summary.plants.push_back(run);
    summary.interrupted = run.stages.interrupted;
    return !run.stages.interrupted;
  };
  const auto test_options = [&](const BatchPlant& plant) {
    RunOptions options = plant.options;
    if (!calibration_plants.empty()) options.calibration = store;
    return options;
  };

  // (1) Every plant; test plants only up to their maps.
  for (const auto& plant : manifest.plants) {
    RunOptions options = plant.role == "test" ? test_options(plant) : plant.options;
    if (plant.role == "test") options.to_stage = "uncertainty";
    if (plant.role == "calibration") options.calibration.clear();
    if (!run_plant(plant, options)) return finish("interrupted");
  }
  // (2) The store from the calibration plants' held-out residuals.
  if (calibration_plants.empty()) {
    summary.calibration = "none (no calibration plants)";
  } else {
    BatchCalibrationOptions cal;
    cal.plants = calibration_plants;
    cal.calibration.preset = manifest.plants.front().options.preset;
    cal.calibration.frames_per_plant = manifest.plants.front().options.num_frames;
    std::vector<fs::path> inputs;
    for (const auto& p : calibration_plants) inputs.push_back(conformal::ResidualFilePath(p));
    StageSpec spec = MakeStage("calibrate", cal, inputs, {store / "calibration.json", store / "scores.bin"},
                               [cal, store](const StageContext&) {
                                 struct Summary {
                                   conformal::CalibrationSummary s;
                                   fs::path out;
                                   Json ToJson() const { return s.ToJson(); }
                                   std::string BriefReport() const { return CalibrationReport(s, out); }
                                 };
                                 return Summary{CalibrateFromPlants(cal.plants, cal.calibration, store), store};
                               });
    StageRunOptions run;
    run.force = force;
    run.print = print;
    run.label = "batch";
    const StagesSummary cal_summary = RunStages(&record, {spec}, run, context);
    summary.calibration = cal_summary.stages.empty() ? "skipped" : cal_summary.stages[0].status;
  }
  // (3) The test plants' calibration, mesh, guidance and report with the store.
  for (const auto& plant : manifest.plants) {
    if (plant.role != "test") continue;
    if (!run_plant(plant, test_options(plant))) return finish("interrupted");
  }
  return finish("done");
}

}  // namespace plantnerf::pipeline
