// Thread helpers: a small persistent pool with a deterministic ParallelFor (the split of work
// into chunks depends only on the range and the thread count, so results are reproducible for a
// fixed seed and thread count).
#pragma once

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace plantnerf {

// Number of threads to use when an option says 0 ("all"): PLANTNERF_THREADS from the environment
// when set, else AvailableCpus() (available_cpus.h: the Slurm allocation or the affinity mask).
int DefaultThreadCount();

// Lowers the calling thread's priority by `nice` levels (at most to 19; ≤ 0: no change). Threads it
// creates afterwards inherit the level (Linux), so a trainer's pool made after this runs below the
// UI thread too.
void NiceThisThread(int nice);

// A fixed set of worker threads. ParallelFor blocks until all chunks are done. Not re-entrant:
// do not call ParallelFor from inside a task of the same pool.
class ThreadPool {
 public:
  // `num_threads` <= 0 means DefaultThreadCount(). The calling thread also runs a chunk, so a
  // pool of n threads starts n-1 workers.
  explicit ThreadPool(int num_threads = 0);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  // Threads that run work (including the caller).
  int num_threads() const { return num_threads_; }

  // Calls fn(chunk_begin, chunk_end, thread_index) over [begin, end) split into num_threads()
  // contiguous chunks of near-equal size. Exceptions from a task are rethrown here (the first).
  void ParallelFor(int64_t begin, int64_t end,
                   const std::function<void(int64_t, int64_t, int)>& fn);

 private:
  void WorkerLoop(int index);

  int num_threads_ = 1;
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable cv_start_;
  std::condition_variable cv_done_;
  const std::function<void(int64_t, int64_t, int)>* task_ = nullptr;
  int64_t begin_ = 0;
  int64_t end_ = 0;
  uint64_t generation_ = 0;
  int pending_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
};

}  // namespace plantnerf
