// How many CPUs this process may use: what a scheduler allocated, not what the machine has.
#pragma once

namespace plantnerf {

// CPUs this process may use: SLURM_CPUS_PER_TASK when set to a positive count (a Slurm job's
// allocation), else the size of the CPU affinity mask (taskset, cpusets, other schedulers'
// pinning), else std::thread::hardware_concurrency(); at least 1. DefaultThreadCount()
// (threads.h) uses it when PLANTNERF_THREADS is not set.
int AvailableCpus();

}  // namespace plantnerf
