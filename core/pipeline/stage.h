// The stage abstraction of the pipeline. A stage has a name, an options
// struct (`IsValid`, `ToJson`), a run function taking the project folder, the options and a
// StageContext (threads, progress, stop), and a summary (`ToJson`). The concrete stages live in
// <name>_stage.h; the runner (runner.h) sees each one as a StageSpec: its resolved options (hashed
// for the resume check), the files it reads (fingerprinted), the outputs that must exist for it to
// count as done, and a type-erased run function.
//
//   const project::ProjectLayout layout(project);
//   StageSpec spec = MakeStage("uncertainty", options, {layout.CheckpointFile()},
//                              {layout.MapsIndexFile()}, [&](const StageContext& c) {
//                                return RunUncertaintyStage(project, options, c);
//                              });
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "core/util/check.h"
#include "core/util/json.h"
#include "core/util/progress.h"

namespace plantnerf::train {
class Trainer;
}

namespace plantnerf::pipeline {

// Cooperative stop, shared between a signal handler (or a GUI thread) and the running stage.
// RequestStop() is async-signal-safe: it only stores to lock-free atomics and calls
// Trainer::RequestStop (which does the same).
class StopToken {
 public:
  // Asks the running work to stop: the active trainer (if any) stops after its current step and
  // writes a checkpoint; other stages see StopRequested() between steps.
  void RequestStop();
  // True once RequestStop() was called.
  bool StopRequested() const { return requested_.load(); }
  // The trainer that RequestStop() forwards to while it runs (null: none). Set by the train stage.
  void SetActiveTrainer(train::Trainer* trainer) { trainer_.store(trainer); }
  // True while a trainer is registered (a stop then ends training cleanly).
  bool HasActiveTrainer() const { return trainer_.load() != nullptr; }

 private:
  std::atomic<bool> requested_{false};
  std::atomic<train::Trainer*> trainer_{nullptr};
};

// What every stage gets besides its options.
struct StageContext {
  int num_threads = 0;             // worker threads; 0 = all cores
  StopToken* stop = nullptr;       // cooperative stop; null = cannot be stopped
  ProgressCallback progress;       // progress of long loops; null = the default output (bar/lines)
  bool print_progress = true;      // print training progress lines on stderr (false: --json, -q)
  // Set by the runner: the stage was interrupted earlier with the same options and inputs, so it
  // may continue from its partial output (the trainer from model/checkpoint.bin).
  bool resume = false;
  // The "progress" object this stage stored in project.json before it was interrupted (null: none).
  Json previous_progress;
  // Stores `progress` in this stage's project.json record right away (atomically); e.g. the step and
  // active seconds of the last checkpoint. Null outside the runner.
  std::function<void(const Json& progress)> record_progress;

  // True when a stop was requested.
  bool StopRequested() const { return stop != nullptr && stop->StopRequested(); }
};

// How a stage ended, as written in project.json.
enum class StageStatus {
  kDone,         // finished; its outputs are complete
  kInterrupted,  // stopped (SIGINT) or killed before it finished; resumable
  kFailed,       // threw an error; the message is recorded
};
// "done", "interrupted" or "failed".
std::string StageStatusName(StageStatus status);

// What a run function hands back to the runner.
struct StageOutcome {
  StageStatus status = StageStatus::kDone;  // kDone or kInterrupted (errors are thrown)
  Json summary = Json::object();            // the stage summary's ToJson()
  std::string brief;                        // a few lines for the CLI (may be empty)
};

// One stage as the runner sees it.
struct StageSpec {
  std::string name;                            // "select", "pose", "train", ...
  Json options = Json::object();               // resolved options (ToJson), hashed for resume
  std::vector<std::filesystem::path> inputs;   // files / folders it reads (fingerprinted)
  std::vector<std::filesystem::path> outputs;  // files that must exist for "done" to hold
  std::function<StageOutcome(const StageContext&)> run;  // does the work; throws on failure
};

// A stage summary type: anything with `Json ToJson() const`; its brief text comes from
// BriefReport() when it has one, else from `message`, else nothing.
template <typename Summary>
std::string StageBrief(const Summary& summary) {
  if constexpr (requires { summary.BriefReport(); }) {
    return summary.BriefReport();
  } else if constexpr (requires { summary.message; }) {
    return summary.message;
  } else {
    return {};
  }
}

// Builds a StageSpec from an options struct and a run function returning the stage's summary (or
// a StageOutcome). Throws UserError("<name>: <why>") when the options are invalid.
template <typename Options, typename Fn>
StageSpec MakeStage(std::string name, const Options& options,
                    std::vector<std::filesystem::path> inputs,
                    std::vector<std::filesystem::path> outputs, Fn run) {
  std::string error;
  if (!options.IsValid(&error)) throw UserError(name, error);
  StageSpec spec;
  spec.name = std::move(name);
  spec.options = options.ToJson();
  spec.inputs = std::move(inputs);
  spec.outputs = std::move(outputs);
  spec.run = [run = std::move(run)](const StageContext& context) -> StageOutcome {
    auto result = run(context);
    if constexpr (std::is_same_v<decltype(result), StageOutcome>) {
      return result;
    } else {
      return StageOutcome{StageStatus::kDone, result.ToJson(), StageBrief(result)};
    }
  };
  return spec;
}

// The stages of one plant, in pipeline order.
const std::vector<std::string>& PlantStageNames();
// Index of `name` in PlantStageNames(); throws UserError naming `option` and listing the stages
// when it is not one.
int PlantStageIndex(const std::string& name, const std::string& option);

}  // namespace plantnerf::pipeline
