#include "core/util/threads.h"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <string>

#include "core/util/check.h"
#include "core/util/thread_limits.h"

#include <atomic>
#include <numeric>
#include <stdexcept>
#include <vector>

namespace plantnerf {
namespace {

TEST(ThreadPool, CoversRangeExactlyOnce) {
  for (int threads : {1, 2, 3, 8}) {
    ThreadPool pool(threads);
    EXPECT_EQ(pool.num_threads(), threads);
    for (int64_t n : {0, 1, 5, 1000}) {
      std::vector<std::atomic<int>> hits(n);
      pool.ParallelFor(0, n, [&](int64_t b, int64_t e, int) {
        for (int64_t i = b; i < e; ++i) hits[i]++;
      });
      for (int64_t i = 0; i < n; ++i) ASSERT_EQ(hits[i].load(), 1) << threads << " " << n;
    }
  }
}

TEST(ThreadPool, ChunksAreDeterministic) {
  ThreadPool pool(3);
  std::vector<int> owner_a(100), owner_b(100);
  for (auto* owner : {&owner_a, &owner_b}) {
    pool.ParallelFor(0, 100, [&](int64_t b, int64_t e, int t) {
      for (int64_t i = b; i < e; ++i) (*owner)[i] = t;
    });
  }
  EXPECT_EQ(owner_a, owner_b);
  EXPECT_EQ(owner_a.front(), 0);
  EXPECT_EQ(owner_a.back(), 2);
}

TEST(ThreadPool, ExceptionsPropagateAndPoolStaysUsable) {
  ThreadPool pool(2);
  EXPECT_THROW(pool.ParallelFor(0, 10,
                                [](int64_t b, int64_t, int) {
                                  if (b > 0) throw std::runtime_error("boom");
                                }),
               std::runtime_error);
  std::atomic<int64_t> sum{0};
  pool.ParallelFor(0, 100, [&](int64_t b, int64_t e, int) {
    for (int64_t i = b; i < e; ++i) sum += i;
  });
  EXPECT_EQ(sum.load(), 4950);
}

// Issue 17.6: a bounded thread count, and a pool that cannot start its threads fails cleanly
// (it used to hang in pthread_cond_destroy or terminate).
TEST(ThreadPool, CountIsBoundedAndStartFailureIsAUserError) {
  EXPECT_GE(MaxThreadCount(), 8);
  EXPECT_LE(DefaultThreadCount(), MaxThreadCount());
  std::string error;
  EXPECT_TRUE(ThreadCountIsValid(0, "--threads", &error));
  EXPECT_FALSE(ThreadCountIsValid(10000, "--threads", &error));
  EXPECT_NE(error.find("--threads 10000"), std::string::npos) << error;
  EXPECT_FALSE(ThreadCountIsValid(-1, "--threads", &error));
  EXPECT_THROW(ThreadPool(MaxThreadCount() + 1), UserError);

  const pid_t child = fork();
  if (child == 0) {
    alarm(30);  // a hang ends the child with SIGALRM
    long pages = 0;
    std::ifstream("/proc/self/statm") >> pages;
    const rlim_t limit = static_cast<rlim_t>(pages) * sysconf(_SC_PAGESIZE) + (48u << 20);
    const rlimit rl{limit, limit};
    if (setrlimit(RLIMIT_AS, &rl) != 0) _exit(3);
    try {
      ThreadPool pool(MaxThreadCount());  // 8 MB of stack per thread: more than 48 MB
      _exit(4);  // started anyway (small stacks): nothing to check
    } catch (const UserError& e) {
      _exit(std::string(e.what()).find("cannot start") != std::string::npos ? 0 : 5);
    } catch (...) {
      _exit(6);
    }
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << WTERMSIG(status) << " (a hang?)";
  if (WEXITSTATUS(status) == 4) GTEST_SKIP() << "threads started within the memory limit";
  EXPECT_EQ(WEXITSTATUS(status), 0);
}

}  // namespace
}  // namespace plantnerf
