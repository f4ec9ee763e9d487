#include "core/util/threads.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <string>
#include <system_error>

#include <fmt/format.h>

#include "core/util/check.h"
#include "core/util/thread_limits.h"

#include "core/util/available_cpus.h"

namespace plantnerf {

int DefaultThreadCount() {
  if (const char* env = std::getenv("PLANTNERF_THREADS")) {
    const int n = std::atoi(env);
    if (n > 0) return std::min(n, MaxThreadCount());
  }
  return std::max(1, std::min(MaxThreadCount(), AvailableCpus()));
}

int MaxThreadCount() {
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return std::max(8, 4 * cores);
}

bool ThreadCountIsValid(int num_threads, const std::string& option, std::string* error) {
  if (num_threads >= 0 && num_threads <= MaxThreadCount()) return true;
  if (error) {
    *error = fmt::format("{} {} is out of range (expected 0 = all cores, up to {} = 4 × the {} "
                         "cores of this machine)",
                         option, num_threads, MaxThreadCount(),
                         std::max(1u, std::thread::hardware_concurrency()));
  }
  return false;
}

void NiceThisThread(int nice) {
  if (nice <= 0) return;
  const pid_t tid = static_cast<pid_t>(syscall(SYS_gettid));
  const int current = getpriority(PRIO_PROCESS, tid);
  setpriority(PRIO_PROCESS, tid, std::min(19, current + nice));
}

ThreadPool::ThreadPool(int num_threads)
    : num_threads_(num_threads > 0 ? num_threads : DefaultThreadCount()) {
  std::string error;
  if (!ThreadCountIsValid(num_threads_, "threads", &error)) throw UserError("threads", error);
  try {
    workers_.reserve(num_threads_ - 1);
    for (int i = 1; i < num_threads_; ++i) workers_.emplace_back([this, i] { WorkerLoop(i); });
  } catch (const std::system_error& e) {
    // Stop and join the workers that did start (the destructor does not run for a constructor
    // that throws; destroying the condition variables with waiters would hang).
    const size_t started = workers_.size();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    cv_start_.notify_all();
    for (auto& w : workers_) w.join();
    workers_.clear();
    throw UserError("threads",
                    fmt::format("cannot start {} worker threads (started {}): {}", num_threads_ - 1,
                                started, e.what()),
                    "", "fewer threads (--threads) or more memory");
  }
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cv_start_.notify_all();
  for (auto& w : workers_) w.join();
}

namespace {
void ChunkRange(int64_t begin, int64_t end, int n, int i, int64_t* b, int64_t* e) {
  const int64_t size = end - begin;
  *b = begin + size * i / n;
  *e = begin + size * (i + 1) / n;
}
}  // namespace

void ThreadPool::ParallelFor(int64_t begin, int64_t end,
                             const std::function<void(int64_t, int64_t, int)>& fn) {
  if (end <= begin) return;
  if (num_threads_ == 1) {
    fn(begin, end, 0);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    task_ = &fn;
    begin_ = begin;
    end_ = end;
    pending_ = num_threads_ - 1;
    error_ = nullptr;
    ++generation_;
  }
  cv_start_.notify_all();
  std::exception_ptr own_error;
  try {
    int64_t b, e;
    ChunkRange(begin, end, num_threads_, 0, &b, &e);
    if (e > b) fn(b, e, 0);
  } catch (...) {
    own_error = std::current_exception();
  }
  std::unique_lock<std::mutex> lock(mutex_);
  cv_done_.wait(lock, [this] { return pending_ == 0; });
  task_ = nullptr;
  if (own_error) std::rethrow_exception(own_error);
  if (error_) std::rethrow_exception(error_);
}

void ThreadPool::WorkerLoop(int index) {
  uint64_t seen = 0;
  while (true) {
    const std::function<void(int64_t, int64_t, int)>* task;
    int64_t begin, end;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_start_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
      task = task_;
      begin = begin_;
      end = end_;
    }
    try {
      int64_t b, e;
      ChunkRange(begin, end, num_threads_, index, &b, &e);
      if (e > b) (*task)(b, e, index);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!error_) error_ = std::current_exception();
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (--pending_ == 0) cv_done_.notify_one();
    }
  }
}

}  // namespace plantnerf
