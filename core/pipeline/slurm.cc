#include "core/pipeline/slurm.h"

#include <sys/stat.h>

#include <algorithm>

#include <fmt/format.h>

#include "core/pipeline/batch.h"
#include "core/util/check.h"
#include "core/util/file.h"
#include "core/util/install_paths.h"

namespace plantnerf::pipeline {
namespace fs = std::filesystem;
namespace {

bool HasNewline(const std::string& s) { return s.find_first_of("\n\r") != std::string::npos; }

// `s` as one bash word.
std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') out += "'\\''";
    else out += c;
  }
  return out + "'";
}

std::string QuoteAll(const std::vector<std::string>& words) {
  std::string out;
  for (const auto& w : words) {
    out += ' ';
    out += Quote(w);
  }
  return out;
}

std::vector<std::string> StringList(const Json& j, const char* key, const std::string& context) {
  return JsonGetOr<std::vector<std::string>>(j, key, {}, context, "an array of strings");
}

// The #SBATCH header of one job.
std::string Header(const std::string& name, const SlurmJobResources& r, const std::string& array,
                   const fs::path& log) {
  std::string text = "#!/bin/bash\n";
  text += fmt::format("#SBATCH --job-name={}\n", name);
  if (!array.empty()) text += fmt::format("#SBATCH --array={}\n", array);
  if (!r.partition.empty()) text += fmt::format("#SBATCH --partition={}\n", r.partition);
  text += fmt::format("#SBATCH --time={}\n", r.time);
  text += fmt::format("#SBATCH --mem={}\n", r.mem);
  text += "#SBATCH --nodes=1\n#SBATCH --ntasks=1\n";
  text += fmt::format("#SBATCH --cpus-per-task={}\n", r.cpus_per_task);
  text += fmt::format("#SBATCH --output={}\n", log.string());
  // Requeued tasks (preemption, scontrol requeue) append to the same log and continue.
  text += "#SBATCH --open-mode=append\n#SBATCH --requeue\n";
  for (const auto& line : r.sbatch) text += "#SBATCH " + line + "\n";
  return text;
}

std::string Body(const SlurmOptions& o) {
  std::string text = "set -euo pipefail\n";
  text += "echo \"== $(date -u +%FT%TZ) job ${SLURM_JOB_ID:-?} task ${SLURM_ARRAY_TASK_ID:--} "
          "on $(hostname), restart ${SLURM_RESTART_COUNT:-0}, ${SLURM_CPUS_PER_TASK:-?} CPUs\"\n";
  for (const auto& line : o.setup) text += line + "\n";
  return text;
}

}  // namespace

bool SlurmJobResources::IsValid(std::string* error) const {
  if (time.empty()) return FailValidation(error, "slurm time is empty (expected e.g. 04:00:00)");
  if (mem.empty()) return FailValidation(error, "slurm mem is empty (expected e.g. 8G)");
  if (cpus_per_task < 1) return FailValidation(error, fmt::format("slurm cpus_per_task {} must be ≥ 1", cpus_per_task));
  for (const std::string* s : {&partition, &time, &mem}) {
    if (HasNewline(*s) || s->find(' ') != std::string::npos) {
      return FailValidation(error, fmt::format("slurm value \"{}\" holds a space or a newline", *s));
    }
  }
  for (const auto& line : sbatch) {
    if (HasNewline(line)) return FailValidation(error, fmt::format("slurm sbatch line \"{}\" holds a newline", line));
  }
  return true;
}

Json SlurmJobResources::ToJson() const {
  return {{"partition", partition}, {"time", time}, {"mem", mem}, {"cpus_per_task", cpus_per_task},
          {"sbatch", sbatch}};
}

void SlurmJobResources::UpdateFromJson(const Json& j, const std::string& context) {
  if (!j.is_object()) throw UserError(context, "not a JSON object", DescribeJson(j), "job resources");
  for (const auto& [key, value] : j.items()) {
    if (key != "partition" && key != "time" && key != "mem" && key != "cpus_per_task" && key != "sbatch") {
      throw UserError(context, "unknown key \"" + key + "\"", DescribeJson(value),
                      "partition, time, mem, cpus_per_task, sbatch");
    }
  }
  partition = JsonGetOr<std::string>(j, "partition", partition, context, "a partition name");
  time = JsonGetOr<std::string>(j, "time", time, context, "a time limit such as \"04:00:00\"");
  mem = JsonGetOr<std::string>(j, "mem", mem, context, "a memory size such as \"8G\"");
  cpus_per_task = JsonGetOr<int>(j, "cpus_per_task", cpus_per_task, context, "an integer ≥ 1");
  if (j.contains("sbatch")) {
    // Job-specific lines come after the shared ones.
    for (const auto& line : StringList(j, "sbatch", context)) sbatch.push_back(line);
  }
}

SlurmOptions::SlurmOptions() {
  calibrate.cpus_per_task = 1;
  calibrate.mem = "2G";
  calibrate.time = "00:30:00";
  eval.cpus_per_task = 1;
  eval.mem = "4G";
  eval.time = "01:00:00";
}

bool SlurmOptions::IsValid(std::string* error) const {
  for (const auto* r : {&plants, &calibrate, &test, &eval}) {
    if (!r->IsValid(error)) return false;
  }
  if (max_parallel < 0) return FailValidation(error, fmt::format("slurm max_parallel {} must be ≥ 0", max_parallel));
  for (const std::string* s : {&job_name, &plantnerf}) {
    if (HasNewline(*s)) return FailValidation(error, "slurm job_name / plantnerf holds a newline");
  }
  return true;
}

void SlurmOptions::UpdateFromFile(const fs::path& path) {
  UpdateFromJson(ReadJsonFile(path), path.string());
}

void SlurmOptions::UpdateFromJson(const Json& j, const std::string& context) {
  if (!j.is_object()) throw UserError(context, "not a JSON object", DescribeJson(j), "a Slurm config object");
  static const std::vector<std::string> kKeys = {"partition", "time", "mem", "cpus_per_task", "sbatch",
                                                 "jobs", "max_parallel", "job_name", "plantnerf",
                                                 "setup", "batch_args", "eval_args"};
  for (const auto& [key, value] : j.items()) {
    if (std::find(kKeys.begin(), kKeys.end(), key) == kKeys.end()) {
      throw UserError(context, "unknown key \"" + key + "\"", DescribeJson(value),
                      "partition, time, mem, cpus_per_task, sbatch, jobs, max_parallel, job_name, "
                      "plantnerf, setup, batch_args, eval_args");
    }
  }
  Json shared = Json::object();
  for (const char* key : {"partition", "time", "mem", "cpus_per_task", "sbatch"}) {
    if (j.contains(key)) shared[key] = j[key];
  }
  // Shared keys set every job, except that the small jobs keep their own CPU and memory defaults
  // unless the config names them under "jobs".
  for (auto* r : {&plants, &test}) r->UpdateFromJson(shared, context);
  for (auto* r : {&calibrate, &eval}) {
    Json small = shared;
    small.erase("cpus_per_task");
    small.erase("mem");
    small.erase("time");
    r->UpdateFromJson(small, context);
  }
  if (j.contains("jobs")) {
    const Json& jobs = j["jobs"];
    if (!jobs.is_object()) throw UserError(context + ": jobs", "not a JSON object", DescribeJson(jobs), "{\"plants\": {...}, ...}");
    for (const auto& [name, value] : jobs.items()) {
      SlurmJobResources* r = name == "plants" ? &plants : name == "calibrate" ? &calibrate
                           : name == "test" ? &test : name == "eval" ? &eval : nullptr;
      if (r == nullptr) {
        throw UserError(context + ": jobs", "unknown job \"" + name + "\"", DescribeJson(value),
                        "plants, calibrate, test, eval");
      }
      r->UpdateFromJson(value, context + ": jobs." + name);
    }
  }
  max_parallel = JsonGetOr<int>(j, "max_parallel", max_parallel, context, "an integer ≥ 0");
  job_name = JsonGetOr<std::string>(j, "job_name", job_name, context, "a string");
  plantnerf = JsonGetOr<std::string>(j, "plantnerf", plantnerf, context, "a path to the plantnerf binary");
  if (j.contains("setup")) setup = StringList(j, "setup", context);
  if (j.contains("batch_args")) batch_args = StringList(j, "batch_args", context);
  if (j.contains("eval_args")) eval_args = StringList(j, "eval_args", context);
  std::string error;
  if (!IsValid(&error)) throw UserError(context, error);
}

std::vector<SlurmScript> MakeSlurmScripts(const BatchManifest& manifest, const fs::path& batch_dir_in,
                                          const SlurmOptions& o) {
  std::string error;
  if (!o.IsValid(&error)) throw UserError("--slurm", error);
  const fs::path batch_dir = fs::absolute(batch_dir_in).lexically_normal();
  const fs::path manifest_path = fs::absolute(manifest.path).lexically_normal();
  const fs::path logs = batch_dir / "slurm" / "logs";
  fs::path exe = o.plantnerf.empty() ? ExecutablePath() : fs::path(o.plantnerf);
  if (exe.empty()) exe = "plantnerf";
  const std::string name = o.job_name.empty() ? manifest.name : o.job_name;
  std::vector<std::string> all, test;
  bool has_calibration = false;
  for (const auto& p : manifest.plants) {
    all.push_back(p.name);
    if (p.role == "test") test.push_back(p.name);
    if (p.role == "calibration") has_calibration = true;
  }
  const auto array = [&](size_t n) {
    std::string a = fmt::format("0-{}", n - 1);
    if (o.max_parallel > 0) a += fmt::format("%{}", o.max_parallel);
    return a;
  };
  const std::string batch_cmd = fmt::format("{} batch {} -o {}", Quote(exe.string()),
                                            Quote(manifest_path.string()), Quote(batch_dir.string()));
  const std::string extra = QuoteAll(o.batch_args);
  const auto plant_list = [&](const std::vector<std::string>& names) {
    return "PLANTS=(" + QuoteAll(names).substr(1) + ")\n";
  };

  std::vector<SlurmScript> scripts;
  scripts.push_back({"1_plants.sbatch",
                     Header(name + "-plants", o.plants, array(all.size()), logs / "plants_%A_%a.out") +
                         Body(o) + plant_list(all) +
                         fmt::format("exec {} --phase plants --plant \"${{PLANTS[$SLURM_ARRAY_TASK_ID]}}\"{}\n",
                                     batch_cmd, extra)});
  if (has_calibration) {
    scripts.push_back({"2_calibrate.sbatch",
                       Header(name + "-calibrate", o.calibrate, "", logs / "calibrate_%j.out") + Body(o) +
                           fmt::format("exec {} --phase calibrate{}\n", batch_cmd, extra)});
  }
  if (!test.empty()) {
    scripts.push_back({"3_test.sbatch",
                       Header(name + "-test", o.test, array(test.size()), logs / "test_%A_%a.out") +
                           Body(o) + plant_list(test) +
                           fmt::format("exec {} --phase test --plant \"${{PLANTS[$SLURM_ARRAY_TASK_ID]}}\"{}\n",
                                       batch_cmd, extra)});
  }
  std::string eval = Header(name + "-eval", o.eval, "", logs / "eval_%j.out") + Body(o) +
                     fmt::format("{} --phase summary{} || status=$?\n", batch_cmd, extra);
  const bool skip_eval = o.eval_args.size() == 1 && o.eval_args[0] == "skip";
  if (!skip_eval) {
    eval += fmt::format("{} eval {} -o {}{}\n", Quote(exe.string()), Quote(batch_dir.string()),
                        Quote((batch_dir / "eval").string()), QuoteAll(o.eval_args));
  }
  eval += "exit ${status:-0}\n";
  scripts.push_back({"4_eval.sbatch", eval});

  // The submit script: each job after the previous step's (afterany: see slurm.h).
  const fs::path dir = batch_dir / "slurm";
  std::string submit =
      "#!/bin/bash\n"
      "# Submits the batch's jobs in order; each waits for the previous step to end (afterany).\n"
      "# Prints and writes the job ids to jobs.json. Generated by plantnerf batch --slurm.\n"
      "set -euo pipefail\n";
  submit += fmt::format("cd {}\nmkdir -p {}\n", Quote(dir.string()), Quote(logs.string()));
  submit += "plants=$(sbatch --parsable 1_plants.sbatch)\nplants=${plants%%;*}\nlast=$plants\n";
  submit += "calibrate=\"\"\n";
  if (has_calibration) {
    submit += "calibrate=$(sbatch --parsable --dependency=afterany:$last 2_calibrate.sbatch)\n"
              "calibrate=${calibrate%%;*}\nlast=$calibrate\n";
  }
  submit += "test=\"\"\n";
  if (!test.empty()) {
    submit += "test=$(sbatch --parsable --dependency=afterany:$last 3_test.sbatch)\ntest=${test%%;*}\nlast=$test\n";
  }
  submit += "eval=$(sbatch --parsable --dependency=afterany:$last 4_eval.sbatch)\neval=${eval%%;*}\n";
  submit +=
      "printf '{\"plants\": \"%s\", \"calibrate\": \"%s\", \"test\": \"%s\", \"eval\": \"%s\"}\\n' "
      "\"$plants\" \"$calibrate\" \"$test\" \"$eval\" > jobs.json.tmp && mv jobs.json.tmp jobs.json\n"
      "echo \"plants=$plants calibrate=$calibrate test=$test eval=$eval\"\n";
  scripts.push_back({"submit.sh", submit});
  return scripts;
}

fs::path WriteSlurmScripts(const std::vector<SlurmScript>& scripts, const fs::path& batch_dir) {
  const fs::path dir = fs::absolute(batch_dir).lexically_normal() / "slurm";
  fs::create_directories(dir / "logs");
  for (const auto& s : scripts) {
    const fs::path path = dir / s.name;
    WriteFileAtomic(path, s.text);
    fs::permissions(path, fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec,
                    fs::perm_options::add);
  }
  return dir;
}

}  // namespace plantnerf::pipeline
