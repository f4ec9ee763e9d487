#include "core/util/threads.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace plantnerf
