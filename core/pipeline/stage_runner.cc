#include "core/pipeline/stage_runner.h"

#include <chrono>
#include <exception>
#include <iostream>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/util/check.h"

namespace plantnerf::pipeline {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// record[key] when it is a string, else "" (a hand-edited project.json may hold anything; a value
// of the wrong type counts as absent, so the stage reruns instead of the run failing).
std::string StringOr(const Json& record, const char* key) {
  if (!record.is_object()) return "";
  const auto it = record.find(key);
  return it != record.end() && it->is_string() ? it->get<std::string>() : std::string();
}

// The fingerprint entry of `path` (as stored, or as an older record wrote it: absolute) in a
// recorded list, or null.
const Json* FindFingerprint(const Json& list, const std::string& stored, const std::string& absolute) {
  if (!list.is_array()) return nullptr;
  for (const Json& f : list) {
    if (!f.is_object()) continue;
    const std::string path = StringOr(f, "path");
    if (path == stored || path == absolute) return &f;
  }
  return nullptr;
}

// Same options and inputs as recorded (status aside)? Paths are compared as `paths` writes them
// (relative inside the root), so a moved or copied project is unchanged; a record written with
// absolute paths (before paths were relative) still matches where it lies.
std::string WhyChanged(const StageSpec& spec, const Json& record, const RecordPaths& paths) {
  const std::string hash = StringOr(record, "options_hash");
  if (hash != OptionsHash(paths.Relativize(spec.options)) && hash != OptionsHash(spec.options)) {
    return "options changed";
  }
  const Json& recorded = record.contains("inputs") ? record["inputs"] : Json::array();
  for (const auto& input : spec.inputs) {
    const Json now = FingerprintPath(input, &paths);
    const Json* then = FindFingerprint(recorded, paths.Store(input), input.string());
    if (then == nullptr || !SameFingerprint(*then, now)) return "input changed: " + paths.Store(input);
  }
  return "";
}

void PrintLine(const StageRunOptions& options, const std::string& text) {
  if (!options.print) return;
  std::cerr << (options.label.empty() ? "" : "[" + options.label + "] ") << text << std::endl;
}

}  // namespace

Json StageReport::ToJson() const {
  return {{"name", name}, {"status", status}, {"reason", reason}, {"wall_s", wall_s}};
}

std::string StagesSummary::TimeTable() const {
  std::string text = fmt::format("{:<12} {:<22} {:>9}\n", "stage", "status", "seconds");
  double total = 0;
  for (const auto& s : stages) {
    text += fmt::format("{:<12} {:<22} {:>9.1f}\n", s.name,
                        s.status == "skipped" ? "skipped (up to date)" : s.status, s.wall_s);
    total += s.wall_s;
  }
  text += fmt::format("{:<12} {:<22} {:>9.1f}", "total", interrupted ? "interrupted" : "", total);
  return text;
}

Json StagesSummary::ToJson() const {
  Json list = Json::array();
  for (const auto& s : stages) list.push_back(s.ToJson());
  return {{"stages", list}, {"interrupted", interrupted}, {"wall_s", wall_s}};
}

std::string WhyStageMustRun(const StageSpec& spec, const Json* record, const RecordPaths& paths) {
  if (record == nullptr) return "not run before";
  const std::string status = StringOr(*record, "status");
  if (const std::string changed = WhyChanged(spec, *record, paths); !changed.empty()) return changed;
  if (status != "done") return "was " + (status.empty() ? std::string("unknown") : status);
  for (const auto& output : spec.outputs) {
    if (!fs::exists(output)) return "output missing: " + output.string();
  }
  return "";
}

StagesSummary RunStages(RecordFile* record, const std::vector<StageSpec>& stages,
                        const StageRunOptions& options, const StageContext& context) {
  THROW_CHECK(record != nullptr);
  const Clock::time_point t_call = Clock::now();
  int from = -1;
  if (!options.from.empty()) {
    std::vector<std::string> names;
    for (size_t i = 0; i < stages.size(); ++i) {
      names.push_back(stages[i].name);
      if (stages[i].name == options.from) from = static_cast<int>(i);
    }
    if (from < 0) {
      throw UserError("--from", "not a stage of this run", "\"" + options.from + "\"",
                      fmt::format("one of {}", fmt::join(names, ", ")));
    }
  }
  StagesSummary summary;
  bool earlier_ran = false;
  for (size_t i = 0; i < stages.size(); ++i) {
    const StageSpec& spec = stages[i];
    const std::string counter = fmt::format("[{}/{}] {}", i + 1, stages.size(), spec.name);
    const Json* previous = record->Stage(spec.name);
    const RecordPaths& paths = record->paths();
    std::string why = WhyStageMustRun(spec, previous, paths);
    if (options.force) why = "--force";
    else if (from >= 0 && static_cast<int>(i) >= from) why = "--from " + options.from;
    else if (why.empty() && earlier_ran) why = "an earlier stage ran";
    StageReport report;
    report.name = spec.name;
    if (why.empty()) {
      report.status = "skipped";
      report.reason = "up to date";
      PrintLine(options, counter + ": skipped (up to date)");
      summary.stages.push_back(report);
      continue;
    }
    earlier_ran = true;
    report.reason = why;
    PrintLine(options, fmt::format("{}: running ({})", counter, why));

    StageContext stage_context = context;
    stage_context.resume = previous != nullptr && StringOr(*previous, "status") == "interrupted" &&
                           WhyChanged(spec, *previous, paths).empty() && !options.force &&
                           !(from >= 0 && static_cast<int>(i) >= from);
    stage_context.previous_progress =
        (stage_context.resume && previous->contains("progress")) ? (*previous)["progress"] : Json();
    const Json stored_options = paths.Relativize(spec.options);
    Json entry = {{"status", "interrupted"},
                  {"options", stored_options},
                  {"options_hash", OptionsHash(stored_options)},
                  {"inputs", FingerprintPaths(spec.inputs, &paths)},
                  {"summary", Json::object()},
                  {"message", "started; not finished (stopped or killed)"},
                  {"started", UtcNow()},
                  {"reason", why}};
    if (!stage_context.previous_progress.is_null()) entry["progress"] = stage_context.previous_progress;
    record->SetStage(spec.name, entry);
    record->Save();
    stage_context.record_progress = [&](const Json& progress) {
      entry["progress"] = progress;
      record->SetStage(spec.name, entry);
      record->Save();
    };

    const Clock::time_point t0 = Clock::now();
    StageOutcome outcome;
    try {
      outcome = spec.run(stage_context);
    } catch (const std::exception& e) {
      entry["status"] = "failed";
      entry["message"] = e.what();
      entry["finished"] = UtcNow();
      entry["wall_s"] = SecondsSince(t0);
      record->SetStage(spec.name, entry);
      record->Save();
      PrintLine(options, fmt::format("{}: failed after {:.1f} s", counter, SecondsSince(t0)));
      throw;
    }
    report.wall_s = SecondsSince(t0);
    report.status = StageStatusName(outcome.status);
    report.brief = outcome.brief;
    entry["status"] = report.status;
    entry["summary"] = outcome.summary;
    entry["message"] = outcome.status == StageStatus::kDone ? "" : "stopped; resumable";
    entry["finished"] = UtcNow();
    entry["wall_s"] = report.wall_s;
    // Fingerprint after the run: a stage may legitimately touch what it read (e.g. pose links the
    // frames), and the next run compares against the state it left.
    entry["inputs"] = FingerprintPaths(spec.inputs, &paths);
    record->SetStage(spec.name, entry);
    record->Save();
    if (!outcome.brief.empty() && options.print) std::cerr << outcome.brief << std::endl;
    PrintLine(options, fmt::format("{}: {} in {:.1f} s", counter, report.status, report.wall_s));
    summary.stages.push_back(report);
    if (outcome.status == StageStatus::kInterrupted) {
      summary.interrupted = true;
      break;
    }
  }
  summary.wall_s = SecondsSince(t_call);
  return summary;
}

}  // namespace plantnerf::pipeline
