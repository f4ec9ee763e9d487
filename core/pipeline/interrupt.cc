#include "core/pipeline/interrupt.h"

#include <unistd.h>

#include <atomic>
#include <csignal>

#include "core/util/check.h"

namespace plantnerf::pipeline {
namespace {

std::atomic<StopToken*> g_token{nullptr};

extern "C" void OnSigint(int) {
  StopToken* token = g_token.load();
  if (token != nullptr && token->HasActiveTrainer()) {
    token->RequestStop();
    return;
  }
  static const char kMessage[] = "\ninterrupted: the running stage is left \"interrupted\"\n";
  [[maybe_unused]] const ssize_t n = write(STDERR_FILENO, kMessage, sizeof(kMessage) - 1);
  _exit(kExitInterrupted);
}

}  // namespace

SigintStopsRun::SigintStopsRun(StopToken* token) {
  g_token.store(token);
  previous_ = std::signal(SIGINT, OnSigint);
}

SigintStopsRun::~SigintStopsRun() {
  std::signal(SIGINT, previous_ == SIG_ERR ? SIG_DFL : previous_);
  g_token.store(nullptr);
}

InterruptibleRun::InterruptibleRun(int num_threads, bool print_progress) : sigint_(&stop_) {
  context_.num_threads = num_threads;
  context_.stop = &stop_;
  context_.print_progress = print_progress;
}

}  // namespace plantnerf::pipeline
