// Runs a pipeline stage (`plantnerf train P …`, `plantnerf uncertainty P`, …) as a child process
// on a worker thread, so the UI never blocks: its output lines go to the log panel, Cancel()
// stops it (SIGTERM to the child), and the UI polls running() / exit_code(). The stages write
// their outputs atomically, so a cancelled stage leaves the project as it was or whole.
#pragma once

#include <atomic>
#include <string>
#include <thread>

#include "ui/app_state.h"

namespace plantnerf::ui {

// One child process at a time.
class StageRunner {
 public:
  // Lines of the child's stdout/stderr go to `log` (which must outlive this).
  explicit StageRunner(LogBuffer* log) : log_(log) {}
  // Cancels a running child and joins the worker.
  ~StageRunner();
  StageRunner(const StageRunner&) = delete;
  StageRunner& operator=(const StageRunner&) = delete;

  // Starts `/bin/sh -c command_line`. Returns false (and logs why) when one is still running or
  // the process cannot be started.
  bool Start(const std::string& label, const std::string& command_line);
  // True while the child runs.
  bool running() const { return running_.load(); }
  // Sends SIGTERM to the child (no-op when none runs).
  void Cancel();
  // Blocks until the child has ended (tests; the UI polls running()).
  void Wait();
  // Exit status of the last child (128 + signal when killed; -1 before any has ended).
  int exit_code() const { return exit_code_.load(); }
  // What the last Start() ran ("train", …).
  const std::string& label() const { return label_; }

 private:
  LogBuffer* log_;
  std::thread worker_;
  std::atomic<bool> running_{false};
  std::atomic<int> pid_{-1};
  std::atomic<int> exit_code_{-1};
  std::string label_;
};

// The training curve of model/train_log.csv (step, loss, train and held-out PSNR per row).
struct TrainingCurve {
  std::vector<float> step;          // iterations
  std::vector<float> loss;          // mean batch loss
  std::vector<float> train_psnr;    // dB
  std::vector<float> heldout_psnr;  // dB (NaN where not evaluated)
};

// Reads `csv` (the trainer's train_log.csv); empty when missing. Rows that do not parse are
// skipped (the file may be being written).
TrainingCurve ReadTrainingCurve(const std::filesystem::path& csv);

}  // namespace plantnerf::ui
