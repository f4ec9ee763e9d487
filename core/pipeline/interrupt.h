// Ctrl-C for long CLI runs (plantnerf train, run, batch).
#pragma once

#include "core/pipeline/stage.h"

namespace plantnerf::pipeline {

// Installs a SIGINT handler for the lifetime of the object (the previous one is restored after).
// While a trainer is registered with `token`, Ctrl-C asks it to stop after its current step (it
// writes a checkpoint; the stage ends "interrupted" and the command exits with 130). Otherwise
// the process exits at once with status 130: every output is written atomically and the record
// of the running stage already says "interrupted", so the next run redoes only that stage.
// One instance at a time.
class SigintStopsRun {
 public:
  explicit SigintStopsRun(StopToken* token);
  ~SigintStopsRun();
  SigintStopsRun(const SigintStopsRun&) = delete;
  SigintStopsRun& operator=(const SigintStopsRun&) = delete;

 private:
  void (*previous_)(int) = nullptr;
};

// What a CLI command that runs stages holds: a stop token wired to Ctrl-C (SigintStopsRun) and the
// stage context that carries it.
class InterruptibleRun {
 public:
  // `num_threads` 0 = all cores; `print_progress` false for --json and -q.
  InterruptibleRun(int num_threads, bool print_progress);
  // The context to hand to the stages.
  const StageContext& context() const { return context_; }

 private:
  StopToken stop_;
  StageContext context_;
  SigintStopsRun sigint_;
};

}  // namespace plantnerf::pipeline
