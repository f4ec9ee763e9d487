// Shared by the `plantnerf run` / `plantnerf batch` CLI tests: a tiny posed dataset of the analytic
// sphere scene, a cheap preset, and running the binary as a child process that can be signalled.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "core/io/dataset.h"
#include "core/io/image.h"
#include "core/io/transforms_json.h"
#include "core/util/file.h"
#include "tests/core/train/synthetic_scene.h"
#include "tests/testing.h"

namespace plantnerf::testing::run {
namespace fs = std::filesystem;

// <dir>/images/view_NN.png (24×24, zero-padded so sorted order = dataset order) and
// <dir>/transforms.json of `n` sphere views.
inline fs::path MakeSphereDataset(const fs::path& dir, int n = 12, int size = 24) {
  Dataset dataset;
  int v = 0;
  for (model::ViewInput& view : train::scene::MakeSphereViews(n, size)) {
    const std::string name = fmt::format("view_{:02d}", v);
    const fs::path image = dir / "images" / (name + ".png");
    SaveImage(image, view.image);
    if (v == 0) dataset.cameras.push_back(view.camera);
    dataset.frames.push_back({name, image, 0, view.cam_from_world});
    ++v;
  }
  dataset.bounds = train::scene::SphereBounds();
  WriteTransformsJson(dataset, dir / "transforms.json");
  return dir;
}

// A preset that trains in seconds (checkpoint every 10 steps, no early stop).
inline fs::path WriteTinyPreset(const fs::path& dir) {
  WriteFileAtomic(dir / "tiny.json", R"({
    "parent": "fast",
    "occupancy": {"warmup_updates": 2},
    "sampling": {"step_size": 0.015},
    "training": {"batch_rays": 256, "occupancy_update_interval": 8, "eval_interval": 10,
                 "checkpoint_interval": 10, "log_interval": 5, "mse_warmup_steps": 10,
                 "early_stop": false, "eval_rays": 256}
  })");
  return dir / "tiny.json";
}

// Flags that keep every later stage cheap on the tiny scene.
inline std::string CheapStageFlags() {
  return "--K 2 --mesh-resolution 24 --guide-passes 2 --guide-size 8 --threads 2";
}

// A `plantnerf` child process with stdout and stderr in a log file.
class Child {
 public:
  // Starts `plantnerf <args>` (args split on spaces: no quoting).
  Child(const std::string& args, fs::path log) : log_(std::move(log)) {
    std::vector<std::string> words = {PlantnerfBinary().string()};
    std::istringstream in(args);
    for (std::string w; in >> w;) words.push_back(w);
    pid_ = fork();
    if (pid_ == 0) {
      signal(SIGHUP, SIG_DFL);  // not inherited as ignored (nohup): the SIGHUP tests send it
      const int fd = open(log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(fd, 1);
      dup2(fd, 2);
      std::vector<char*> argv;
      for (auto& w : words) argv.push_back(w.data());
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
  }
  ~Child() {
    if (pid_ > 0 && !reaped_) {
      kill(pid_, SIGKILL);
      Wait();
    }
  }
  // Sends `signal`.
  void Signal(int signal) const { kill(pid_, signal); }
  // Waits for the end; the exit status, or 128 + signal when killed by one.
  int Wait() {
    int status = 0;
    waitpid(pid_, &status, 0);
    reaped_ = true;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  // True while it runs.
  bool Running() {
    int status = 0;
    if (reaped_) return false;
    const pid_t r = waitpid(pid_, &status, WNOHANG);
    if (r == 0) return true;
    reaped_ = true;
    exit_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return false;
  }
  // The exit status recorded by Running() when it saw the end.
  int early_exit() const { return exit_; }
  // The log so far.
  std::string Log() const { return fs::exists(log_) ? ReadFileToString(log_) : ""; }

 private:
  fs::path log_;
  pid_t pid_ = -1;
  bool reaped_ = false;
  int exit_ = -1;
};

// Waits (up to `timeout_s`) until `path` exists while `child` runs; false when it did not appear.
inline bool WaitForFile(Child* child, const fs::path& path, double timeout_s = 120) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < timeout_s) {
    if (fs::exists(path)) return true;
    if (!child->Running()) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

// How many times `needle` occurs in `text`.
inline int Count(const std::string& text, const std::string& needle) {
  int n = 0;
  for (size_t p = text.find(needle); p != std::string::npos; p = text.find(needle, p + 1)) ++n;
  return n;
}

}  // namespace plantnerf::testing::run
