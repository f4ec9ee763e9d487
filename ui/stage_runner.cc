#include "ui/stage_runner.h"

#include <fmt/format.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace plantnerf::ui {

StageRunner::~StageRunner() {
  Cancel();
  if (worker_.joinable()) worker_.join();
}

bool StageRunner::Start(const std::string& label, const std::string& command_line) {
  if (running_.load()) {
    log_->Add(LogLevel::kWarning, fmt::format("{} is still running", label_));
    return false;
  }
  if (worker_.joinable()) worker_.join();
  int fds[2];
  if (pipe(fds) != 0) {
    log_->Add(LogLevel::kError, "cannot create a pipe for the stage");
    return false;
  }
  const pid_t pid = fork();
  if (pid < 0) {
    close(fds[0]);
    close(fds[1]);
    log_->Add(LogLevel::kError, "cannot fork the stage process");
    return false;
  }
  if (pid == 0) {
    dup2(fds[1], STDOUT_FILENO);
    dup2(fds[1], STDERR_FILENO);
    close(fds[0]);
    close(fds[1]);
    execl("/bin/sh", "sh", "-c", command_line.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  close(fds[1]);
  label_ = label;
  pid_ = pid;
  exit_code_ = -1;
  running_ = true;
  log_->Add(LogLevel::kInfo, fmt::format("{}: {}", label, command_line));
  worker_ = std::thread([this, fd = fds[0], pid]() {
    FILE* in = fdopen(fd, "r");
    char buffer[4096];
    while (in && std::fgets(buffer, sizeof(buffer), in)) {
      std::string line(buffer);
      while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.pop_back();
      // Progress bars rewrite one line with \r: keep the last state.
      const size_t cr = line.rfind('\r');
      if (cr != std::string::npos) line = line.substr(cr + 1);
      if (!line.empty()) log_->Add(LogLevel::kInfo, line);
    }
    if (in) std::fclose(in);
    int status = 0;
    waitpid(pid, &status, 0);
    const int code = WIFEXITED(status) ? WEXITSTATUS(status)
                                       : (WIFSIGNALED(status) ? 128 + WTERMSIG(status) : -1);
    exit_code_ = code;
    pid_ = -1;
    log_->Add(code == 0 ? LogLevel::kInfo : LogLevel::kWarning,
              fmt::format("{} ended with exit code {}", label_, code));
    running_ = false;
  });
  return true;
}

void StageRunner::Cancel() {
  const int pid = pid_.load();
  if (pid > 0 && running_.load()) kill(pid, SIGTERM);
}

void StageRunner::Wait() {
  if (worker_.joinable()) worker_.join();
}

TrainingCurve ReadTrainingCurve(const std::filesystem::path& csv) {
  TrainingCurve curve;
  std::ifstream in(csv);
  if (!in) return curve;
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<float> v;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) {
      char* end = nullptr;
      const float x = std::strtof(cell.c_str(), &end);
      v.push_back(end == cell.c_str() ? NAN : x);
    }
    if (v.size() < 5 || !std::isfinite(v[0])) continue;
    curve.step.push_back(v[0]);
    curve.loss.push_back(v[2]);
    curve.train_psnr.push_back(v[3]);
    curve.heldout_psnr.push_back(v[4]);
  }
  return curve;
}

}  // namespace plantnerf::ui
