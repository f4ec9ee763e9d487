#include "core/pipeline/batch.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <iostream>
#include <optional>
#include <set>

#include <fmt/format.h>

#include "core/conformal/calibration_store.h"
#include "core/conformal/residual_file.h"
#include "core/pipeline/batch_status.h"
#include "core/pipeline/calibration_stage.h"
#include "core/pipeline/stage_runner.h"
#include "core/util/file.h"
#include "core/util/lock_file.h"
#include "core/util/output_paths.h"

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
            {"frames_per_plant", calibration.frames_per_plant},
            {"calibrate_on", std::string(conformal::StratumName(calibration.calibrate_on))}};
  }
};

// batch.json's entry of a plant run.
Json PlantEntry(const BatchPlant& plant, const PlantRunSummary& run) {
  Json j = run.ToJson();
  j["role"] = plant.role;
  j["status"] = run.stages.interrupted ? "interrupted" : "done";
  return j;
}

// True when the project's project.json records `stage` as done.
bool RecordedStageDone(const fs::path& project, const std::string& stage) {
  try {
    const fs::path path = ProjectRecordPath(project);
    if (!fs::exists(path)) return false;
    const Json j = ReadJsonFile(path);
    const Json stages = j.value("stages", Json::object());
    return stages.contains(stage) && stages[stage].is_object() && stages[stage].value("status", "") == "done";
  } catch (const std::exception&) {
    return false;
  }
}

// True when batch.json records the calibrate step as done and the store is there (a store left
// by an earlier run whose calibration now failed does not count).
bool CalibrationDone(const fs::path& batch_dir) {
  std::error_code ec;
  if (!fs::exists(batch_dir / "calibration" / "calibration.json", ec)) return false;
  try {
    const Json j = ReadJsonFile(batch_dir / "batch.json");
    const Json stages = j.value("stages", Json::object());
    return stages.contains("calibrate") && stages["calibrate"].is_object() &&
           stages["calibrate"].value("status", "") == "done";
  } catch (const std::exception&) {
    return false;
  }
}

// The stage a failed plant run recorded as failed (project.json), or "".
std::string FailedStage(const fs::path& project) {
  try {
    const fs::path path = ProjectRecordPath(project);
    if (!fs::exists(path)) return "";
    const Json j = ReadJsonFile(path);
    const Json stages = j.value("stages", Json::object());
    for (const auto& [name, s] : stages.items()) {
      if (s.is_object() && s.value("status", "") == "failed") return name;
    }
  } catch (const std::exception&) {
  }
  return "";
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
    const std::string named = fmt::format("{} (\"{}\")", where, plant.name);
    plant.options.UpdateFromJson(overrides, named, base);
    std::string error;
    if (!plant.options.IsValid(&error)) throw UserError(named, error);
    try {
      DetectInputKind(plant.options.input);
    } catch (const UserError& e) {
      throw UserError(where + ".input", e.what());
    }
    manifest.plants.push_back(std::move(plant));
  }
  return manifest;
}

std::string BatchPhaseName(BatchPhase phase) {
  switch (phase) {
    case BatchPhase::kAll: return "all";
    case BatchPhase::kPlants: return "plants";
    case BatchPhase::kCalibrate: return "calibrate";
    case BatchPhase::kTest: return "test";
    case BatchPhase::kSummary: return "summary";
  }
  return "all";
}

BatchPhase ParseBatchPhase(const std::string& text, const std::string& option) {
  for (BatchPhase p : {BatchPhase::kAll, BatchPhase::kPlants, BatchPhase::kCalibrate,
                       BatchPhase::kTest, BatchPhase::kSummary}) {
    if (BatchPhaseName(p) == text) return p;
  }
  throw UserError(option, "unknown batch phase", "\"" + text + "\"", "all, plants, calibrate, test or summary");
}

bool BatchRunOptions::IsValid(std::string* error) const {
  if (shard_count < 1 || shard_index < 0 || shard_index >= shard_count) {
    return FailValidation(error, fmt::format("--shard {}/{} out of range, expected I/N with 0 ≤ I < N",
                                             shard_index, shard_count));
  }
  if (!std::isfinite(checkpoint_minutes)) {
    return FailValidation(error, "--checkpoint-minutes must be a number ≥ 0");
  }
  return true;
}

void ParseShard(const std::string& text, const std::string& option, int* index, int* count) {
  const size_t slash = text.find('/');
  const auto bad = [&]() {
    return UserError(option, "not a shard", "\"" + text + "\"", "I/N with 0 ≤ I < N, e.g. 0/4");
  };
  if (slash == std::string::npos) throw bad();
  const std::string a = text.substr(0, slash), b = text.substr(slash + 1);
  const auto digits = [](const std::string& s) {
    return !s.empty() && s.size() < 9 && std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); });
  };
  if (!digits(a) || !digits(b)) throw bad();
  *index = std::stoi(a);
  *count = std::stoi(b);
  if (*count < 1 || *index >= *count) throw bad();
}

std::vector<const BatchPlant*> SelectBatchPlants(const BatchManifest& manifest,
                                                 const BatchRunOptions& options) {
  for (const auto& name : options.plants) {
    const bool known = std::any_of(manifest.plants.begin(), manifest.plants.end(),
                                   [&](const BatchPlant& p) { return p.name == name; });
    if (!known) {
      std::string names;
      for (const auto& p : manifest.plants) names += (names.empty() ? "" : ", ") + p.name;
      throw UserError("--plant", "not a plant of " + manifest.path.string(), "\"" + name + "\"",
                      "one of " + names);
    }
  }
  std::vector<const BatchPlant*> out;
  for (size_t i = 0; i < manifest.plants.size(); ++i) {
    const BatchPlant& p = manifest.plants[i];
    if (!options.plants.empty() &&
        std::find(options.plants.begin(), options.plants.end(), p.name) == options.plants.end()) {
      continue;
    }
    if (static_cast<int>(i % static_cast<size_t>(options.shard_count)) != options.shard_index) continue;
    out.push_back(&p);
  }
  return out;
}

Json PlantFailure::ToJson() const {
  return {{"plant", plant}, {"phase", phase}, {"stage", stage}, {"message", message}};
}

Json BatchSummary::ToJson() const {
  Json list = Json::array();
  for (const auto& p : plants) list.push_back(p.ToJson());
  Json failed = Json::array();
  for (const auto& f : failures) failed.push_back(f.ToJson());
  return {{"batch", batch_dir.string()},
          {"plants", list},
          {"calibration", calibration},
          {"calibration_plants_used", calibration_plants_used},
          {"calibration_plants_total", calibration_plants_total},
          {"failed", failed},
          {"interrupted", interrupted},
          {"wall_s", wall_s}};
}

std::string BatchSummary::TimeTable() const {
  std::string text;
  for (const auto& p : plants) {
    text += fmt::format("== {}\n{}\n", p.project.filename().string(), p.stages.TimeTable());
  }
  text += fmt::format("batch calibration: {}", calibration);
  if (calibration_plants_total > 0) {
    text += fmt::format(" ({} of {} calibration plants)", calibration_plants_used, calibration_plants_total);
  }
  text += fmt::format("\nbatch total {:.1f} s{}", wall_s, interrupted ? " (interrupted)" : "");
  if (!failures.empty()) {
    text += fmt::format("\n== {} failed plant{}", failures.size(), failures.size() == 1 ? "" : "s");
    for (const auto& f : failures) {
      text += fmt::format("\n{} ({}{}): {}", f.plant, f.phase, f.stage.empty() ? "" : ", stage " + f.stage,
                          f.message);
    }
  }
  return text;
}

BatchSummary RunBatch(const BatchManifest& manifest, const fs::path& batch_dir_in,
                      const BatchRunOptions& options, const StageContext& context) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError("batch", error);
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path batch_dir = (batch_dir_in.empty() ? fs::absolute(manifest.path).parent_path()
                                                   : fs::absolute(batch_dir_in)).lexically_normal();
  const std::vector<const BatchPlant*> selected = SelectBatchPlants(manifest, options);
  const BatchPhase phase = options.phase;
  const bool whole = phase == BatchPhase::kAll;
  const bool print = options.print;
  CreateDirectories(batch_dir, "batch folder");
  // The whole-batch phases write batch.json: one of them at a time per batch folder. The plant
  // phases (array tasks) run side by side and rely on each plant project's own lock.
  std::optional<DirectoryLock> lock;
  if (phase != BatchPhase::kPlants && phase != BatchPhase::kTest) lock.emplace(batch_dir, "batch");
  const fs::path manifest_copy = batch_dir / "manifest.json";
  std::error_code ec;
  if (!fs::equivalent(manifest.path, manifest_copy, ec) &&
      (whole || !fs::exists(manifest_copy, ec))) {
    WriteJsonFile(manifest_copy, manifest.raw);
  }
  // batch.json is written by the whole-batch phases only (all, calibrate, summary): array tasks
  // of the plant phases run at the same time and keep to their own status files.
  const bool writes_record = phase != BatchPhase::kPlants && phase != BatchPhase::kTest;
  std::optional<RecordFile> record;
  if (writes_record) {
    record.emplace(batch_dir / "batch.json");
    record->json()["format"] = "plantnerf batch 1";
    record->json()["name"] = manifest.name;
    if (!record->json().contains("plants") || !record->json()["plants"].is_object()) {
      record->json()["plants"] = Json::object();
    }
    if (whole) {
      record->json()["status"] = "running";
      record->Save();
    }
  }

  BatchSummary summary;
  summary.batch_dir = batch_dir;
  summary.calibration = "not run (this phase)";
  const fs::path store = batch_dir / "calibration";
  for (const auto& plant : manifest.plants) {
    if (plant.role == "calibration") ++summary.calibration_plants_total;
  }
  const auto finish = [&](const char* status) {
    summary.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (record && (whole || phase == BatchPhase::kSummary)) {
      const std::vector<PlantStatus> statuses = ReadBatchStatus(manifest, batch_dir);
      record->json()["plant_status"] = BatchStatusJson(statuses)["plants"];
      Json failed = Json::array();
      for (const auto& s : statuses) {
        if (s.state == "failed") {
          failed.push_back(PlantFailure{s.plant, s.phase, s.stage, s.reason}.ToJson());
        }
      }
      record->json()["failed"] = failed;
      record->json()["status"] = status;
      record->json()["wall_s"] = summary.wall_s;
      record->Save();
    }
    return summary;
  };
  // Runs one plant's part; false when it was interrupted (the batch stops). A failure is
  // recorded (status file, summary) and rethrown unless keep_going.
  const auto run_plant = [&](const BatchPlant& plant, RunOptions run, const char* part) {
    run.force = options.force;
    if (options.checkpoint_minutes >= 0) run.checkpoint_minutes = options.checkpoint_minutes;
    PlantStatus status;
    status.plant = plant.name;
    status.role = plant.role;
    status.phase = part;
    status.state = "running";
    WritePlantStatus(batch_dir, status);
    try {
      PlantRunSummary result = RunPlant(batch_dir / plant.name, run, context, print, plant.name, batch_dir);
      status.state = result.stages.interrupted ? "interrupted" : "done";
      WritePlantStatus(batch_dir, status);
      if (record && whole) {
        record->json()["plants"][plant.name] = PlantEntry(plant, result);
        record->Save();
      }
      summary.interrupted = result.stages.interrupted;
      summary.plants.push_back(std::move(result));
      return !summary.interrupted;
    } catch (const std::exception& e) {
      // The message names the manifest and the plant; batch.json never goes on saying "running".
      const std::string where = fmt::format("{}: plant \"{}\"", manifest.path.string(), plant.name);
      status.state = "failed";
      status.stage = FailedStage(batch_dir / plant.name);
      status.reason = where + ": " + e.what();
      WritePlantStatus(batch_dir, status);
      summary.failures.push_back({plant.name, part, status.stage, e.what()});
      if (print) {
        std::cerr << "[" << plant.name << "] failed" << (status.stage.empty() ? "" : " in " + status.stage)
                  << ": " << e.what() << (options.keep_going ? " (going on with the others)" : "")
                  << std::endl;
      }
      if (!options.keep_going) {
        if (record) {
          record->json()["status"] = "failed";
          record->json()["message"] = status.reason;
          record->Save();
        }
        if (dynamic_cast<const UserError*>(&e) != nullptr) throw UserError(where, e.what());
        throw;
      }
      return true;
    }
  };
  // A plant that cannot run its part (e.g. a test plant without maps): recorded as failed.
  const auto fail_plant = [&](const BatchPlant& plant, const char* part, const std::string& why) {
    PlantStatus status;
    status.plant = plant.name;
    status.role = plant.role;
    status.phase = part;
    status.state = "failed";
    status.reason = why;
    WritePlantStatus(batch_dir, status);
    summary.failures.push_back({plant.name, part, "", why});
    if (print) std::cerr << "[" << plant.name << "] failed: " << why << std::endl;
    if (!options.keep_going) throw UserError(PlantStatusPath(batch_dir, plant.name).string(), why);
  };
  const bool has_calibration_plants = summary.calibration_plants_total > 0;
  const auto test_options = [&](const BatchPlant& plant) {
    RunOptions run = plant.options;
    if (has_calibration_plants) run.calibration = store;
    return run;
  };

  // (1) The plants; test plants only up to their maps.
  if (whole || phase == BatchPhase::kPlants) {
    for (const BatchPlant* plant : selected) {
      RunOptions run = plant->role == "test" ? test_options(*plant) : plant->options;
      if (plant->role == "test") run.to_stage = "uncertainty";
      if (plant->role == "calibration") run.calibration.clear();
      if (!run_plant(*plant, run, "plants")) return finish("interrupted");
    }
  }
  // (2) The store from the held-out residuals of the calibration plants that finished.
  if (whole || phase == BatchPhase::kCalibrate) {
    if (!has_calibration_plants) {
      summary.calibration = "none (no calibration plants)";
    } else {
      BatchCalibrationOptions cal;
      for (const auto& plant : manifest.plants) {
        if (plant.role != "calibration") continue;
        const PlantStatus s = ReadPlantStatus(batch_dir, plant.name, plant.role);
        const bool finished = s.state.empty() ? RecordedStageDone(batch_dir / plant.name, "uncertainty")
                                              : s.phase == "plants" && s.state == "done";
        if (finished) cal.plants.push_back(batch_dir / plant.name);
      }
      summary.calibration_plants_used = static_cast<int>(cal.plants.size());
      if (print) {
        std::cerr << fmt::format("[batch] calibration from {} of {} calibration plants (the others did not finish)",
                                 cal.plants.size(), summary.calibration_plants_total)
                  << std::endl;
      }
      if (record) {
        record->json()["calibration_plants"] = {{"used", cal.plants.size()},
                                                {"total", summary.calibration_plants_total}};
      }
      if (cal.plants.empty()) {
        summary.calibration = "failed: no calibration plant finished its maps";
        if (record) {
          record->SetStage("calibrate", {{"status", "failed"}, {"message", summary.calibration}, {"finished", UtcNow()}});
          record->Save();
        }
        if (!options.keep_going || phase == BatchPhase::kCalibrate) {
          throw UserError((batch_dir / "status").string(), "no calibration plant finished its maps",
                          "", "at least one calibration plant done (plantnerf batch --status)");
        }
      } else {
        cal.calibration.preset = manifest.plants.front().options.preset;
        cal.calibration.frames_per_plant = manifest.plants.front().options.num_frames;
        std::vector<fs::path> inputs;
        for (const auto& p : cal.plants) inputs.push_back(conformal::ResidualFilePath(p));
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
        run.force = options.force;
        run.print = print;
        run.label = "batch";
        const StagesSummary cal_summary = RunStages(&*record, {spec}, run, context);
        summary.calibration = cal_summary.stages.empty() ? "skipped" : cal_summary.stages[0].status;
      }
    }
  }
  // (3) The test plants' calibration, mesh, guidance and report with the store.
  if (whole || phase == BatchPhase::kTest) {
    for (const BatchPlant* plant : selected) {
      if (plant->role != "test") continue;
      if (!RecordedStageDone(batch_dir / plant->name, "uncertainty")) {
        const PlantStatus before = ReadPlantStatus(batch_dir, plant->name, plant->role);
        fail_plant(*plant, "test",
                   before.state == "failed" && before.phase == "plants"
                       ? "its maps failed earlier: " + before.reason
                       : "its maps are not done (status \"" + before.Summary() + "\")");
        continue;
      }
      if (has_calibration_plants && !CalibrationDone(batch_dir)) {
        fail_plant(*plant, "test", "no calibration store " + store.string() + " (the calibration failed or did not run)");
        continue;
      }
      if (!run_plant(*plant, test_options(*plant), "test")) return finish("interrupted");
    }
  }
  return finish(summary.interrupted ? "interrupted" : summary.failures.empty() ? "done" : "done with failures");
}

}  // namespace plantnerf::pipeline
