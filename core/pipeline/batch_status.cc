#include "core/pipeline/batch_status.h"

#include <unistd.h>

#include <cstdlib>
#include <map>

#include <fmt/format.h>

#include "core/pipeline/batch.h"
#include "core/pipeline/record_file.h"
#include "core/util/check.h"
#include "core/util/file.h"

namespace plantnerf::pipeline {
namespace fs = std::filesystem;
namespace {

std::string Env(const char* name) {
  const char* v = std::getenv(name);
  return v != nullptr ? v : "";
}

std::string SchedulerJob() {
  const std::string array_job = Env("SLURM_ARRAY_JOB_ID");
  const std::string task = Env("SLURM_ARRAY_TASK_ID");
  if (!array_job.empty() && !task.empty()) return array_job + "_" + task;
  return Env("SLURM_JOB_ID");
}

std::string HostName() {
  char name[256] = {};
  if (gethostname(name, sizeof(name) - 1) != 0) return "";
  return name;
}

// The stage a running plant is in: the one its project.json records as started, not finished.
std::string CurrentStage(const fs::path& project) {
  std::error_code ec;
  const fs::path path = project / "project.json";
  if (!fs::is_regular_file(path, ec)) return "";
  try {
    const Json j = ReadJsonFile(path);
    if (!j.contains("stages") || !j["stages"].is_object()) return "";
    std::string current;
    for (const auto& [name, s] : j["stages"].items()) {
      if (s.is_object() && s.value("status", "") == "interrupted" && !s.contains("finished")) {
        current = name;
        if (s.contains("progress") && s["progress"].is_object() && s["progress"].contains("step")) {
          current += fmt::format(" (checkpoint at step {})", s["progress"]["step"].dump());
        }
      }
    }
    return current;
  } catch (const std::exception&) {
    return "";  // being rewritten or hand-edited: the table just shows no stage
  }
}

}  // namespace

Json PlantStatus::ToJson() const {
  return {{"plant", plant}, {"role", role},     {"phase", phase}, {"state", state},
          {"stage", stage}, {"reason", reason}, {"updated", updated}, {"host", host},
          {"pid", pid},     {"job", job}};
}

PlantStatus PlantStatus::FromJson(const Json& j, const std::string& context) {
  if (!j.is_object()) throw UserError(context, "not a JSON object", DescribeJson(j), "a plant status");
  PlantStatus s;
  const auto str = [&](const char* key) { return JsonGetOr<std::string>(j, key, "", context, "a string"); };
  s.plant = str("plant");
  s.role = str("role");
  s.phase = str("phase");
  s.state = str("state");
  s.stage = str("stage");
  s.reason = str("reason");
  s.updated = str("updated");
  s.host = str("host");
  s.pid = JsonGetOr<int64_t>(j, "pid", 0, context, "an integer");
  s.job = str("job");
  return s;
}

bool PlantStatus::Finished() const {
  if (state != "done") return false;
  return role == "test" ? phase == "test" : phase == "plants";
}

std::string PlantStatus::Summary() const {
  if (state.empty()) return "pending";
  if (state == "done" && !Finished()) return "pending (calibration)";
  return state;
}

fs::path PlantStatusPath(const fs::path& batch_dir, const std::string& plant) {
  return batch_dir / "status" / (plant + ".json");
}

void WritePlantStatus(const fs::path& batch_dir, PlantStatus status) {
  status.updated = UtcNow();
  status.host = HostName();
  status.pid = static_cast<int64_t>(getpid());
  status.job = SchedulerJob();
  WriteJsonFile(PlantStatusPath(batch_dir, status.plant), status.ToJson());
}

PlantStatus ReadPlantStatus(const fs::path& batch_dir, const std::string& plant,
                            const std::string& role) {
  const fs::path path = PlantStatusPath(batch_dir, plant);
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    PlantStatus s;
    s.plant = plant;
    s.role = role;
    return s;
  }
  PlantStatus s = PlantStatus::FromJson(ReadJsonFile(path), path.string());
  s.plant = plant;
  s.role = role;
  return s;
}

std::vector<PlantStatus> ReadBatchStatus(const BatchManifest& manifest, const fs::path& batch_dir) {
  std::vector<PlantStatus> out;
  for (const auto& p : manifest.plants) out.push_back(ReadPlantStatus(batch_dir, p.name, p.role));
  return out;
}

std::string BatchStatusTable(const std::vector<PlantStatus>& plants, const fs::path& batch_dir) {
  std::string text = fmt::format("{:<16} {:<12} {:<22} {:<12} {:<21} {:<12} {}\n", "plant", "role",
                                 "status", "stage", "updated", "job", "reason");
  std::map<std::string, int> counts;
  for (const auto& p : plants) {
    const std::string summary = p.Summary();
    ++counts[summary.rfind("pending", 0) == 0 ? "pending" : summary];
    std::string stage = p.stage;
    if (p.state == "running" || p.state == "interrupted") stage = CurrentStage(batch_dir / p.plant);
    text += fmt::format("{:<16} {:<12} {:<22} {:<12} {:<21} {:<12} {}\n", p.plant, p.role, summary,
                        stage.empty() ? "-" : stage, p.updated.empty() ? "-" : p.updated,
                        p.job.empty() ? "-" : p.job, p.reason);
  }
  text += fmt::format("{} plants:", plants.size());
  const char* sep = " ";
  for (const char* key : {"done", "running", "interrupted", "failed", "pending"}) {
    if (counts.count(key)) {
      text += fmt::format("{}{} {}", sep, counts[key], key);
      sep = ", ";
    }
  }
  return text;
}

Json BatchStatusJson(const std::vector<PlantStatus>& plants) {
  Json list = Json::array();
  Json counts = Json::object();
  for (const auto& p : plants) {
    list.push_back(p.ToJson());
    const std::string summary = p.Summary();
    const std::string key = summary.rfind("pending", 0) == 0 ? "pending" : summary;
    counts[key] = counts.value(key, 0) + 1;
  }
  return {{"plants", list}, {"counts", counts}};
}

}  // namespace plantnerf::pipeline
