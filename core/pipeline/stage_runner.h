// Runs a list of stages against a record file (project.json), skipping what is up to date.
//
// Resume rule: a stage is skipped ("skipped (up to date)") when its record says done, its options
// hash and input fingerprints are unchanged, its outputs exist, and no earlier stage ran in this
// call. Otherwise it runs, and so does every stage after it. A stage recorded as interrupted with
// unchanged options and inputs runs with StageContext::resume set (the trainer continues from its
// checkpoint). Before a stage runs its record is written as "interrupted" (so a SIGKILL leaves
// the truth on disk); afterwards as "done", "interrupted" (stopped) or "failed" (with the error,
// which is then rethrown). The record file is rewritten atomically each time. Options and input
// paths are recorded as record->paths() writes them (relative inside its root), so a moved or
// copied project or batch folder is still up to date.
#pragma once

#include <string>
#include <vector>

#include "core/pipeline/record_file.h"
#include "core/pipeline/stage.h"

namespace plantnerf::pipeline {

// How RunStages decides what to run.
struct StageRunOptions {
  bool force = false;     // run every stage, up to date or not (default false)
  std::string from;       // run this stage and every later one; empty (default): none forced
  bool print = true;      // one line per stage on stderr as it starts and ends (default true)
  std::string label;      // prefix of those lines, e.g. the plant name (default none)
};

// What happened to one stage in this call.
struct StageReport {
  std::string name;
  std::string status;    // "done", "skipped", "interrupted" or "failed"
  std::string reason;    // why it ran ("options changed", "input changed: ...") or was skipped
  double wall_s = 0.0;   // time spent in this call (0 when skipped)
  std::string brief;     // the stage's few lines (empty when skipped)
  // {"name", "status", "reason", "wall_s"}.
  Json ToJson() const;
};

// What RunStages did.
struct StagesSummary {
  std::vector<StageReport> stages;  // in order; stages after an interrupted one are absent
  bool interrupted = false;         // a stage was stopped (the caller exits with 130)
  double wall_s = 0.0;              // wall time of the call
  // A table "stage  status  seconds" with a total line, for the CLI.
  std::string TimeTable() const;
  // {"stages": [...], "interrupted", "wall_s"}.
  Json ToJson() const;
};

// Why `spec` must run given its previous record (null: none); empty when it is up to date. Paths
// in the record are read as `paths` writes them (RecordFile::paths()).
std::string WhyStageMustRun(const StageSpec& spec, const Json* record, const RecordPaths& paths);

// Runs `stages` in order as described at the top. Stops after an interrupted stage; rethrows the
// error of a failed stage after recording it. `options.from` must name one of `stages` (UserError
// otherwise).
StagesSummary RunStages(RecordFile* record, const std::vector<StageSpec>& stages,
                        const StageRunOptions& options, const StageContext& context);

}  // namespace plantnerf::pipeline
