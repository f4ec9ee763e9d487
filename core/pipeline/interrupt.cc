#include "core/pipeline/interrupt.h"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstring>

#include "core/util/check.h"

namespace plantnerf::pipeline {
namespace {

std::atomic<StopToken*> g_token{nullptr};
std::atomic<int> g_exit_code{0};
std::atomic<bool> g_stop_sent{false};
std::atomic<bool> g_installed{false};

void WriteStderr(const char* text) {
  [[maybe_unused]] const ssize_t n = write(STDERR_FILENO, text, std::strlen(text));
}

// Async-signal-safe: atomics, write(2), _exit(2) and StopToken::RequestStop only.
extern "C" void OnStopSignal(int signal) {
  const int code = signal == SIGINT ? kExitInterrupted : kExitStopped;
  g_exit_code.store(code);
  StopToken* token = g_token.load();
  if (token != nullptr && token->HasActiveTrainer() && !g_stop_sent.exchange(true)) {
    token->RequestStop();
    WriteStderr(signal == SIGINT ? "\nSIGINT" : signal == SIGTERM ? "\nSIGTERM" : "\nSIGHUP");
    WriteStderr(": stopping after the current step with a checkpoint (signal again to exit now)\n");
    return;
  }
  if (token != nullptr) token->RequestStop();
  WriteStderr("\ninterrupted: the running stage is left \"interrupted\"; run the same command again "
              "to continue\n");
  _exit(code);
}

}  // namespace

void InstallStopSignalHandlers() {
  if (g_installed.exchange(true)) return;
  for (const int signal : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction action;
    std::memset(&action, 0, sizeof(action));
    action.sa_handler = OnStopSignal;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESTART;
    struct sigaction previous;
    if (sigaction(signal, nullptr, &previous) == 0 && signal == SIGHUP &&
        previous.sa_handler == SIG_IGN) {
      continue;  // nohup: keep ignoring hang-ups
    }
    sigaction(signal, &action, nullptr);
  }
}

int StopSignalExitCode() { return g_exit_code.load(); }

InterruptibleRun::InterruptibleRun(int num_threads, bool print_progress) {
  context_.num_threads = num_threads;
  context_.stop = &stop_;
  context_.print_progress = print_progress;
  InstallStopSignalHandlers();
  g_stop_sent.store(false);
  g_token.store(&stop_);
}

InterruptibleRun::~InterruptibleRun() { g_token.store(nullptr); }

int InterruptibleRun::ExitCode() const {
  const int code = StopSignalExitCode();
  return code != 0 ? code : kExitInterrupted;
}

}  // namespace plantnerf::pipeline
