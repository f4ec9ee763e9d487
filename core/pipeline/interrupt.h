// Stop signals for CLI runs: SIGINT (Ctrl-C), SIGTERM and SIGHUP (a batch scheduler's or a closed
// terminal's stop: Slurm, Kubernetes and systemd stop jobs with SIGTERM).
//
// While a trainer runs (plantnerf train, run, batch), the first signal asks it to stop after its
// current step: it writes a checkpoint, the stage ends "interrupted" in project.json and the
// command exits with StopSignalExitCode(); the same command run again continues bit for bit. A
// second signal, or a signal while no trainer runs, exits at once with that code: every output is
// written atomically and the record of a running stage already says "interrupted", so the next
// run redoes only that stage.
//
// Exit codes: 130 after SIGINT (the shell's 128 + 2), 75 after SIGTERM or SIGHUP (kExitStopped,
// sysexits' EX_TEMPFAIL, "try again": a clean, resumable stop that a scheduler may requeue; unlike
// 143, which a shell reports for a process that SIGTERM killed outright).
#pragma once

#include "core/pipeline/stage.h"

namespace plantnerf {
// Exit code of a command stopped by SIGTERM or SIGHUP: resumable, may be requeued (EX_TEMPFAIL).
// SIGINT keeps kExitInterrupted (130).
constexpr int kExitStopped = 75;
}  // namespace plantnerf

namespace plantnerf::pipeline {

// Installs the process-wide handler for SIGINT, SIGTERM and SIGHUP (once; later calls do nothing).
// A SIGHUP that the process inherited as ignored (nohup) stays ignored. Called by the CLI's main
// before any command runs and by InterruptibleRun.
void InstallStopSignalHandlers();

// The exit code for the last stop signal received: 130 (SIGINT), 75 (SIGTERM, SIGHUP), or 0 when
// none came.
int StopSignalExitCode();

// What a CLI command that runs stages holds: a stop token that the stop signals trigger while the
// object lives, and the stage context that carries it. One instance at a time.
class InterruptibleRun {
 public:
  // `num_threads` 0 = all cores; `print_progress` false for --json and -q.
  InterruptibleRun(int num_threads, bool print_progress);
  ~InterruptibleRun();
  InterruptibleRun(const InterruptibleRun&) = delete;
  InterruptibleRun& operator=(const InterruptibleRun&) = delete;

  // The context to hand to the stages.
  const StageContext& context() const { return context_; }
  // The exit code of a run that ended interrupted: StopSignalExitCode(), or 130 when no signal
  // came (a stop requested otherwise).
  int ExitCode() const;

 private:
  StopToken stop_;
  StageContext context_;
};

}  // namespace plantnerf::pipeline
