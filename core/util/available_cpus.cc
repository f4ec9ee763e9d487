#include "core/util/available_cpus.h"

#include <sched.h>

#include <algorithm>
#include <cstdlib>
#include <thread>

namespace plantnerf {

int AvailableCpus() {
  if (const char* env = std::getenv("SLURM_CPUS_PER_TASK")) {
    const int n = std::atoi(env);
    if (n > 0) return n;
  }
  cpu_set_t mask;
  CPU_ZERO(&mask);
  if (sched_getaffinity(0, sizeof(mask), &mask) == 0) {
    const int n = CPU_COUNT(&mask);
    if (n > 0) return n;
  }
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

}  // namespace plantnerf
