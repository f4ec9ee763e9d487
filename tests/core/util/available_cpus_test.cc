// AvailableCpus: the job's allocation (SLURM_CPUS_PER_TASK) first, then the affinity mask; and
// DefaultThreadCount follows it unless PLANTNERF_THREADS says otherwise.
#include <gtest/gtest.h>
#include <sched.h>
#include <stdlib.h>

#include <string>

#include "core/util/available_cpus.h"
#include "core/util/threads.h"

namespace plantnerf {
namespace {

// Sets an environment variable for the scope of the object (restores the old value after).
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = getenv(name)) old_ = old, had_ = true;
    if (value) setenv(name, value, 1);
    else unsetenv(name);
  }
  ~ScopedEnv() {
    if (had_) setenv(name_, old_.c_str(), 1);
    else unsetenv(name_);
  }

 private:
  const char* name_;
  std::string old_;
  bool had_ = false;
};

TEST(AvailableCpus, SlurmCpusPerTaskWins) {
  ScopedEnv threads("PLANTNERF_THREADS", nullptr);
  ScopedEnv slurm("SLURM_CPUS_PER_TASK", "3");
  EXPECT_EQ(AvailableCpus(), 3);
  EXPECT_EQ(DefaultThreadCount(), 3);
  ScopedEnv explicit_threads("PLANTNERF_THREADS", "5");
  EXPECT_EQ(DefaultThreadCount(), 5);
}

TEST(AvailableCpus, AffinityMaskWithoutSlurm) {
  ScopedEnv threads("PLANTNERF_THREADS", nullptr);
  ScopedEnv slurm("SLURM_CPUS_PER_TASK", nullptr);
  cpu_set_t old_mask;
  ASSERT_EQ(sched_getaffinity(0, sizeof(old_mask), &old_mask), 0);
  EXPECT_EQ(AvailableCpus(), CPU_COUNT(&old_mask));
  // Pin to one CPU: the count follows the mask, not the machine.
  int first = 0;
  while (!CPU_ISSET(first, &old_mask)) ++first;
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(first, &one);
  ASSERT_EQ(sched_setaffinity(0, sizeof(one), &one), 0);
  EXPECT_EQ(AvailableCpus(), 1);
  EXPECT_EQ(DefaultThreadCount(), 1);
  ASSERT_EQ(sched_setaffinity(0, sizeof(old_mask), &old_mask), 0);
  // A value that is not a positive count is ignored.
  ScopedEnv bad("SLURM_CPUS_PER_TASK", "zero");
  EXPECT_EQ(AvailableCpus(), CPU_COUNT(&old_mask));
}

}  // namespace
}  // namespace plantnerf
